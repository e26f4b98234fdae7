// The specular lobe of a material lit by a known light (README.md, "Methods"; the thesis's chapter
// 5): what
// `--method global` evaluates, and what its material fit (scene/material_fit.h) differentiates,
// through the same templated expression.
//  * Phong (the thesis, §3.3, eq. 3.9): cos^n of the angle between the view and the light's mirror
//    direction about the normal.
//  * Blinn-Phong, the physically motivated variant (the thesis's Torrance-Sparrow suggestion in its
//    simplest microfacet form): cos^n of the angle between the normal and the half vector of
//    light and view.
// Both are 0 where the light or the viewer is behind the surface.
//
// Lights have a size (README.md, "Methods", step 6; not in the thesis, whose lights are points). A
// sphere light of radius r at distance d subtends the angle beta = asin(r / d), and a near-mirror
// shows its disc: a flat-topped highlight with a hard edge (sharp_highlight's, measured in its
// EXRs: a plateau at 6-8 falling to the background within one pixel), which no single cos^n bell
// matches. The lobe is therefore flat over the disc and falls off from its edge: cos^n(max(0, theta
// - beta)), theta the angle the point light's lobe uses (for broad lobes a smaller flat top,
// FlatTopRad). This is the "representative point" approximation of Karis (Real Shading in Unreal
// Engine 4, 2013), which takes the light direction closest to the reflected ray; for Blinn-Phong
// the half vector turns half as far, so beta / 2. beta = 0 is the point light exactly.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

#include "appearance/phong_lobe.h"

namespace lumitree {

enum class LobeShape : uint8_t { kPhong = 0, kBlinnPhong = 1, kGgx = 2, kMicrofacet = 3 };

inline std::string_view LobeShapeName(LobeShape s) {
  switch (s) {
    case LobeShape::kBlinnPhong:
      return "blinn-phong";
    case LobeShape::kGgx:
      return "ggx";
    case LobeShape::kMicrofacet:
      return "microfacet";
    default:
      return "phong";
  }
}
// Whether the exponent is of a half-angle (Blinn-Phong's, GGX's): about four times a Phong
// exponent of the same width.
inline bool UsesHalfVector(LobeShape s) { return s != LobeShape::kPhong; }
// Blinn-Phong's exponent is about four times the Phong one of the same half-width; at least 1.
inline double PhongEquivalentExponent(LobeShape shape, double exponent) {
  return UsesHalfVector(shape) ? std::max(1.0, 0.25 * exponent) : exponent;
}
inline std::optional<LobeShape> ParseLobeShape(std::string_view s) {
  if (s == "phong") return LobeShape::kPhong;
  if (s == "blinn-phong") return LobeShape::kBlinnPhong;
  if (s == "ggx") return LobeShape::kGgx;
  if (s == "microfacet") return LobeShape::kMicrofacet;
  return std::nullopt;
}

// The mirror direction of unit `v` about unit normal `n` (pbrt's Reflect): 2 (n.v) n - v. The
// global model's lobe centre (the light's mirror direction) and the light estimate's rays (a
// peak's mirror direction) are both this.
template <typename S>
Eigen::Matrix<S, 3, 1> Reflect(const Eigen::Matrix<S, 3, 1>& v, const Eigen::Matrix<S, 3, 1>& n) {
  return S(2) * n.dot(v) * n - v;
}

// The flat top's angular radius for a light of angular radius beta: beta where the bell is much
// narrower than the disc, shrinking to 0 where it is much broader (its variance 1/n against
// beta^2): beta^3 / (beta^2 + 1/n). A broad lobe convolved with a small disc is a slightly broader
// bell, not a plateau, and its fitted exponent absorbs the widening. Measured on an unseen
// two-sphere scene (a mirror, n ~ 3000, and a glossy sphere, n ~ 50; 256 px): highlight PSNR 20.11
// dB with the plain beta, 20.28 dB with this; sharp_highlight 13.91 dB either way.
template <typename T>
T FlatTopRad(const T& beta_rad, const T& exponent) {
  return beta_rad * beta_rad * beta_rad / (beta_rad * beta_rad + T(1.0) / exponent);
}

// The GGX (Trowbridge-Reitz) distribution over its peak, of the cosine c of a half-angle: with
// alpha^2 = 2 / (n + 2), the roughness at which Beckmann's distribution has Blinn-Phong's
// exponent n (Walter et al. 2007), it is (alpha^2 / (c^2 (alpha^2 - 1) + 1))^2. Near its peak it
// is Blinn-Phong's bell; away from it its tail falls as an inverse square, where the bell falls
// as a Gaussian. Principled BSDF's specular is GGX.
template <typename T>
T GgxFalloff(const T& c, const T& exponent) {
  if (c <= T(0.0)) return T(0.0);
  const T a2 = T(2.0) / (exponent + T(2.0));
  const T d = a2 / (c * c * (a2 - T(1.0)) + T(1.0));
  return d * d;
}

// cos(max(0, theta - b)) from c = cos(theta): 1 within b, and beyond it c cos(b) + sin(theta)
// sin(b). sin(theta) = sqrt(1 - c^2) is only taken where c < cos(b) < 1, so its derivative stays
// finite.
template <typename T>
T ShiftedCos(const T& c, const T& b) {
  if (!(b > T(0.0))) return c;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T cos_b = cos(b);
  if (c >= cos_b) return T(1.0);
  if (c <= T(-1.0)) return T(-1.0);  // rounding past the antipode; every lobe is 0 there
  return c * cos_b + sqrt(T(1.0) - c * c) * sin(b);
}

// cos^n(max(0, theta - b)) from c = cos(theta), b = FlatTopRad(beta, n): 1 over the flat top
// (theta <= b), then the bell from its edge.
template <typename T>
T DiscFalloff(const T& c, const T& exponent, const T& beta_rad) {
  if (!(beta_rad > T(0.0))) return PhongFalloff(c, exponent);
  return PhongFalloff(ShiftedCos(c, FlatTopRad(beta_rad, exponent)), exponent);
}

// An area light's weight on a lobe (native/README.md, "Lights"), from cos_e, the cosine of the
// angle between the emitter's normal and the way to the point. A lobe much narrower than the
// light's disc mirrors the disc's radiance, which a flat emitter sends alike every way; a lobe
// much broader gathers the light's intensity, which falls to cos_e of its value on the axis.
// Between them the weight shares the two as FlatTopRad shares a flat top and a bell: with
// s = beta^2 / (beta^2 + 1/n) (n of Phong's scale), s + (1 - s) cos_e. 0 behind the emitter; 1
// at cos_e >= 1, which every other light passes.
template <typename T>
T EmitterWeight(const T& cos_e, const T& beta_rad, const T& phong_exponent) {
  if (cos_e >= T(1.0)) return T(1.0);
  if (!(cos_e > T(0.0))) return T(0.0);
  const T b2 = beta_rad * beta_rad;
  const T sharp = b2 / (b2 + T(1.0) / phong_exponent);
  return sharp + (T(1.0) - sharp) * cos_e;
}

// A lobe's exponent on Phong's scale: a quarter of a half-vector one's (PhongEquivalentExponent,
// without its floor, for the solvers' types).
template <typename T>
T PhongScaleExponent(LobeShape shape, const T& exponent) {
  return UsesHalfVector(shape) ? T(0.25) * exponent : exponent;
}

// GGX about the mirror direction: theta, the angle between the view and the light's mirror
// direction, is about twice the half vector's angle from the normal, so the distribution takes
// the cosine of theta / 2, from the flat top's edge. Measured against the half vector's own GGX
// on the example scenes (128 px), this one fits Cycles' highlights better.
template <typename T>
T MirrorGgxFalloff(const T& c, const T& exponent, const T& beta_rad) {
  using std::sqrt;
  const T shifted = beta_rad > T(0.0) ? ShiftedCos(c, FlatTopRad(beta_rad, T(0.25) * exponent)) : c;
  if (shifted <= T(-1.0)) return T(0.0);
  return GgxFalloff(sqrt((T(1.0) + shifted) * T(0.5)), exponent);
}

// Cook-Torrance's microfacet lobe with GGX (Walter et al. 2007), as the radiance it reflects
// per unit of the light's irradiance on its axis: D(n.h) G2(l, v) F(v.h) / (4 n.v), the n.l of
// the irradiance cancelling the BRDF's. D is GgxFalloff (1 at its peak), G2 Smith's separable
// masking and shadowing for GGX, G1(x) = 2x / (x + sqrt(a^2 + (1 - a^2) x^2)), and F Schlick's
// Fresnel over its value at normal incidence, F0 = 0.04 (Principled BSDF's default Specular of
// 0.5): 1 + (1 / F0 - 1)(1 - v.h)^5. Scaled by 4 so that it is 1 at its peak seen along the
// normal. Towards grazing, 1/n.v and F brighten it and G darkens it, so a rough lobe's peak
// leaves the mirror direction (the off-specular peak), which the lobes about the mirror
// direction above do not have. nh is the (flat-topped) cosine of the half vector's angle.
template <typename T>
T MicrofacetFalloff(const T& nh, const T& nl, const T& nv, const T& vh, const T& exponent) {
  using std::sqrt;
  const T a2 = T(2.0) / (exponent + T(2.0));
  const T g1_l = T(2.0) * nl / (nl + sqrt(a2 + (T(1.0) - a2) * nl * nl));
  const T g1_v = T(2.0) * nv / (nv + sqrt(a2 + (T(1.0) - a2) * nv * nv));
  const T m = T(1.0) - vh;
  const T m2 = m * m;
  const T fresnel = T(1.0) + T(1.0 / 0.04 - 1.0) * m2 * m2 * m;
  return GgxFalloff(nh, exponent) * g1_l * g1_v * fresnel / nv;
}

// n, l, v: unit normal, unit direction towards the light (its centre), unit direction towards
// the viewer. angular_radius_rad: the light's beta as seen from the point (0: a point light).
template <typename T>
T SpecularFalloff(LobeShape shape, const T* n, const T* l, const T* v, const T& exponent,
                  const T& angular_radius_rad) {
  using std::sqrt;
  const T nl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
  const T nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
  if (nl <= T(0.0) || nv <= T(0.0)) return T(0.0);
  if (shape == LobeShape::kPhong || shape == LobeShape::kGgx) {
    // v . (2 (n.l) n - l)
    const T c = T(2.0) * nl * nv - (l[0] * v[0] + l[1] * v[1] + l[2] * v[2]);
    return shape == LobeShape::kPhong ? DiscFalloff(c, exponent, angular_radius_rad)
                                      : MirrorGgxFalloff(c, exponent, angular_radius_rad);
  }
  const T h[3] = {l[0] + v[0], l[1] + v[1], l[2] + v[2]};
  const T len_sq = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
  if (len_sq <= T(1e-24)) return T(0.0);
  const T len = sqrt(len_sq);
  const T c = (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / len;
  if (shape == LobeShape::kBlinnPhong) return DiscFalloff(c, exponent, T(0.5) * angular_radius_rad);
  const T vh = (v[0] * h[0] + v[1] * h[1] + v[2] * h[2]) / len;
  const T beta = T(0.5) * angular_radius_rad;
  const T flat = beta > T(0.0) ? ShiftedCos(c, FlatTopRad(beta, exponent)) : c;
  return MicrofacetFalloff(flat, nl, nv, vh, exponent);
}

}  // namespace lumitree
