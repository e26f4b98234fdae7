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

enum class LobeShape : uint8_t { kPhong = 0, kBlinnPhong = 1 };

inline std::string_view LobeShapeName(LobeShape s) {
  return s == LobeShape::kBlinnPhong ? "blinn-phong" : "phong";
}
// Blinn-Phong's exponent is about four times the Phong one of the same half-width; at least 1.
inline double PhongEquivalentExponent(LobeShape shape, double exponent) {
  return shape == LobeShape::kBlinnPhong ? std::max(1.0, 0.25 * exponent) : exponent;
}
inline std::optional<LobeShape> ParseLobeShape(std::string_view s) {
  if (s == "phong") return LobeShape::kPhong;
  if (s == "blinn-phong") return LobeShape::kBlinnPhong;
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

// cos^n(max(0, theta - b)) from c = cos(theta), b = FlatTopRad(beta, n): 1 over the flat top
// (theta <= b), and beyond it cos(theta - b) = c cos(b) + sin(theta) sin(b). sin(theta) =
// sqrt(1 - c^2) is only taken where c < cos(b) < 1, so its derivative stays finite.
template <typename T>
T DiscFalloff(const T& c, const T& exponent, const T& beta_rad) {
  if (!(beta_rad > T(0.0))) return PhongFalloff(c, exponent);
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T beta = FlatTopRad(beta_rad, exponent);
  const T cos_beta = cos(beta);
  if (c >= cos_beta) return T(1.0);
  if (c <= T(-1.0)) return T(0.0);  // rounding past the antipode; the lobe is 0 there anyway
  const T sin_theta = sqrt(T(1.0) - c * c);
  return PhongFalloff(c * cos_beta + sin_theta * sin(beta), exponent);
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
  if (shape == LobeShape::kPhong) {
    // v . (2 (n.l) n - l)
    const T c = T(2.0) * nl * nv - (l[0] * v[0] + l[1] * v[1] + l[2] * v[2]);
    return DiscFalloff(c, exponent, angular_radius_rad);
  }
  const T h[3] = {l[0] + v[0], l[1] + v[1], l[2] + v[2]};
  const T len_sq = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
  if (len_sq <= T(1e-24)) return T(0.0);
  const T c = (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / sqrt(len_sq);
  return DiscFalloff(c, exponent, T(0.5) * angular_radius_rad);
}

}  // namespace lumitree
