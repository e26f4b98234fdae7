// A spot light's cone (native/README.md, "Lights"): Blender's spot light as Cycles shades it. A
// spot is a point light whose intensity towards a point at angle theta off its axis is its
// on-axis intensity times cos(theta) inside the cone, 0 outside it, and eased to 0 over the rim:
// with c = cos(theta), c_h the cosine of the cone's half-angle (Blender's Size is the whole
// angle) and w = (1 - c_h) blend the rim's width in cosine (Blender's Blend, 0 a hard edge),
// the share is c smoothstep((c - c_h) / w) for c_h < c < c_h + w, c above it and 0 below. The
// same templated expression is rendered, and differentiated by the shading fit
// (scene/shading_light_fit.h).
#pragma once

namespace lumitree {

// The share of a spot's on-axis intensity it sends at cos_axis off its axis, in [0, 1].
template <typename T>
T SpotConeShare(const T& cos_axis, const T& cos_half_angle, const T& blend) {
  if (!(cos_axis > cos_half_angle)) return T(0.0);
  const T rim = (T(1.0) - cos_half_angle) * blend;
  const T inside = cos_axis - cos_half_angle;
  if (!(inside < rim)) return cos_axis;
  const T x = inside / rim;
  return cos_axis * x * x * (T(3.0) - T(2.0) * x);
}

}  // namespace lumitree
