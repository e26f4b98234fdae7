// The residual of one light-field sample under a material's specular lobe (scene/material_fit.h):
// the observed colour against the leaf's background plus the lobe of every light the leaf sees,
// both compressed by log(1 + x). Highlights are far brighter than anything else (a mirror's is
// 20 times the white point here); uncompressed, a Huber loss treats their cores as outliers and
// the fit follows the peak's height instead of the highlight's extent, which is what an image
// shows once it saturates. Measured at 256 px, highlight PSNR of global: sharp_highlight 9.36 ->
// 9.76 dB, glossy_spheres 23.82 -> 23.93 dB, two_lights 24.64 -> 24.62 dB. The parameters are
// the exponent's logarithm (so that one step means the same from n = 1 to 10^4, and n stays
// positive) and the specular colour; LightSampleCost (the light refinement, scene/light_refine.h)
// adds one light's position or direction and its size.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include "appearance/global_appearance.h"
#include "appearance/specular_lobe.h"
#include "appearance/spot_cone.h"
#include "fit/bounds.h"

namespace lumitree {

// A material's specular lobe as solver parameters, two blocks side by side: the exponent's
// logarithm (1) and the colour (3).
struct SpecularParameters {
  double log_exponent[1] = {0.0};
  double rgb[3] = {0.0, 0.0, 0.0};

  static SpecularParameters From(const SceneMaterial& m) {
    return {{std::log(std::max(1.0f, m.exponent))},
            {m.specular_rgb[0], m.specular_rgb[1], m.specular_rgb[2]}};
  }
  void WriteTo(SceneMaterial* m) const {
    m->exponent = static_cast<float>(std::exp(log_exponent[0]));
    m->specular_rgb = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]);
  }
  bool AllFinite() const {
    return std::isfinite(log_exponent[0]) && std::isfinite(rgb[0]) && std::isfinite(rgb[1]) &&
           std::isfinite(rgb[2]);
  }
};

// A light as one leaf sees it: the unit direction to its centre, its angular radius, for an
// area light the cosine off its normal towards the leaf and for a spot light its cone's share
// there (1 for the others).
struct LitDirection {
  Eigen::Vector3d to_light;
  double angular_radius_rad = 0.0;
  double emission_cosine = 1.0;
  double spot_share = 1.0;
};

// No clipping sensor: every observed channel is exact.
inline constexpr double kNoClip = std::numeric_limits<double>::infinity();

// log(1 + observed) - log(1 + background + ks * falloff), per channel. A channel observed at the
// sensor's clip level (fit/terms.h) only bounds the model from below: a model above it costs
// nothing (the thesis's virtual colours).
template <typename T>
void CompressedResidual(const Eigen::Vector3d& observed, const Eigen::Vector3d& background,
                        const T* specular_rgb, const T& falloff, T* r,
                        double clip_level = kNoClip) {
  using std::log1p;
  for (int c = 0; c < 3; ++c) {
    r[c] = T(std::log1p(std::max(observed[c], 0.0))) -
           log1p(T(std::max(background[c], 0.0)) + specular_rgb[c] * falloff);
    if (observed[c] >= clip_level - kClipTolerance && r[c] < T(0.0)) r[c] = T(0.0);
  }
}

// The same residual for a prediction of background + `added` (linear RGB, per channel).
inline Eigen::Vector3d CompressedResidualOf(const Eigen::Vector3d& observed,
                                            const Eigen::Vector3d& background,
                                            const Eigen::Vector3d& added,
                                            double clip_level = kNoClip) {
  Eigen::Vector3d r;
  const double one = 1.0;
  CompressedResidual(observed, background, added.data(), one, r.data(), clip_level);
  return r;
}

// A residual's cost under `loss` as Ceres counts it: half of rho(|r|^2). The held-out
// judgements (scene/light_worth.h, lobe_choice.h, environment_fit.h) sum it.
inline double LossCost(const Eigen::Vector3d& r, const ceres::LossFunction& loss) {
  double rho[3];
  loss.Evaluate(r.squaredNorm(), rho);
  return 0.5 * rho[0];
}

// The summed falloff of lights held fixed.
template <typename T>
T FixedLightsFalloff(LobeShape shape, const T* n, const T* v,
                     const std::vector<LitDirection>& lights, const T& exponent) {
  T falloff(0.0);
  for (const LitDirection& l : lights) {
    const T lt[3] = {T(l.to_light.x()), T(l.to_light.y()), T(l.to_light.z())};
    const T beta(l.angular_radius_rad);
    T f = SpecularFalloff(shape, n, lt, v, exponent, beta);
    if (l.emission_cosine < 1.0)
      f *= EmitterWeight(T(l.emission_cosine), beta, PhongScaleExponent(shape, exponent));
    if (l.spot_share < 1.0) f *= T(l.spot_share);
    falloff += f;
  }
  return falloff;
}

struct SpecularSampleCost {
  // Residuals 3 (r, g, b); parameters: SpecularParameters' log_exponent, rgb.
  static ceres::CostFunction* Create(LobeShape shape, const Eigen::Vector3d& normal,
                                     std::vector<LitDirection> lights,
                                     const Eigen::Vector3d& to_camera,
                                     const Eigen::Vector3d& background,
                                     const Eigen::Vector3d& observed, double clip_level = kNoClip) {
    auto* cost =
        new SpecularSampleCost(shape, normal, std::move(lights), to_camera, background, observed);
    cost->clip_level = clip_level;
    return new ceres::AutoDiffCostFunction<SpecularSampleCost, 3, 1, 3>(cost);
  }

  SpecularSampleCost(LobeShape shape, const Eigen::Vector3d& normal,
                     std::vector<LitDirection> lights, const Eigen::Vector3d& to_camera,
                     const Eigen::Vector3d& background, const Eigen::Vector3d& observed)
      : shape(shape),
        normal(normal),
        lights(std::move(lights)),
        to_camera(to_camera),
        background(background),
        observed(observed) {}

  template <typename T>
  bool operator()(const T* log_exponent, const T* specular_rgb, T* r) const {
    using std::exp;
    const T n[3] = {T(normal.x()), T(normal.y()), T(normal.z())};
    const T v[3] = {T(to_camera.x()), T(to_camera.y()), T(to_camera.z())};
    const T falloff = FixedLightsFalloff(shape, n, v, lights, exp(log_exponent[0]));
    CompressedResidual(observed, background, specular_rgb, falloff, r, clip_level);
    return true;
  }

  LobeShape shape;
  Eigen::Vector3d normal;
  std::vector<LitDirection> lights;
  Eigen::Vector3d to_camera, background, observed;
  double clip_level = kNoClip;
};

// The same residual with one light free: `light` is a point or area light's position (metres) or
// a directional light's direction (any length; a SphereManifold keeps it unit), `size` its radius
// (metres) or angular radius (radians). An area or spot light's normal (`facing`), and a spot's
// cone, stay as the shading set them (scene/shading_light_fit.h). The leaf's other lights stay
// fixed.
struct LightSampleCost {
  // Residuals 3 (r, g, b); parameters: the light's position or direction (3) and size (1),
  // then SpecularParameters' log_exponent, rgb. `light` gives the type and an area light's normal.
  static ceres::CostFunction* Create(LobeShape shape, const SceneLight& light,
                                     const Eigen::Vector3d& position_m,
                                     const Eigen::Vector3d& normal,
                                     std::vector<LitDirection> other_lights,
                                     const Eigen::Vector3d& to_camera,
                                     const Eigen::Vector3d& background,
                                     const Eigen::Vector3d& observed, double clip_level = kNoClip) {
    auto* cost = new LightSampleCost(shape, light.type, position_m, normal, std::move(other_lights),
                                     to_camera, background, observed);
    cost->clip_level = clip_level;
    cost->facing = light.direction.cast<double>();
    cost->spot_cos_half_angle = light.spot_cos_half_angle;
    cost->spot_blend = light.spot_blend;
    return new ceres::AutoDiffCostFunction<LightSampleCost, 3, 3, 1, 1, 3>(cost);
  }

  LightSampleCost(LobeShape shape, LightType type, const Eigen::Vector3d& position_m,
                  const Eigen::Vector3d& normal, std::vector<LitDirection> other_lights,
                  const Eigen::Vector3d& to_camera, const Eigen::Vector3d& background,
                  const Eigen::Vector3d& observed)
      : shape(shape),
        type(type),
        position_m(position_m),
        normal(normal),
        other_lights(std::move(other_lights)),
        to_camera(to_camera),
        background(background),
        observed(observed) {}

  template <typename T>
  bool operator()(const T* light, const T* size, const T* log_exponent, const T* specular_rgb,
                  T* r) const {
    using std::asin;
    using std::exp;
    using std::sqrt;
    const bool located = type != LightType::kDirectional;
    T d[3];
    for (int c = 0; c < 3; ++c) d[c] = located ? light[c] - T(position_m[c]) : light[c];
    const T len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(len > T(1e-9))) return false;
    const T l[3] = {d[0] / len, d[1] / len, d[2] / len};
    // An area light: the cosine off its normal towards the point, which shrinks its disc; a spot
    // light: the cosine off its axis.
    const bool aimed = type == LightType::kArea || type == LightType::kSpot;
    const T cos_e =
        aimed ? -(T(facing.x()) * l[0] + T(facing.y()) * l[1] + T(facing.z()) * l[2]) : T(1.0);
    T beta = size[0];
    if (located) {
      // Behind an area light the lobe is 0 (below); its disc is then taken whole.
      const T r = type == LightType::kArea && cos_e > T(0.0) ? size[0] * sqrt(cos_e) : size[0];
      beta = r < len ? asin(r / len) : T(0.5 * std::numbers::pi);
    }
    const T n[3] = {T(normal.x()), T(normal.y()), T(normal.z())};
    const T v[3] = {T(to_camera.x()), T(to_camera.y()), T(to_camera.z())};
    const T exponent = exp(log_exponent[0]);
    T own = SpecularFalloff(shape, n, l, v, exponent, beta);
    if (type == LightType::kArea)
      own *= EmitterWeight(cos_e, beta, PhongScaleExponent(shape, exponent));
    if (type == LightType::kSpot)
      own *= SpotConeShare(cos_e, T(spot_cos_half_angle), T(spot_blend));
    const T falloff = own + FixedLightsFalloff(shape, n, v, other_lights, exponent);
    CompressedResidual(observed, background, specular_rgb, falloff, r, clip_level);
    return true;
  }

  LobeShape shape;
  LightType type;
  Eigen::Vector3d position_m, normal;
  Eigen::Vector3d facing = Eigen::Vector3d::UnitZ();  // an area or spot light's normal
  double spot_cos_half_angle = 0.0, spot_blend = 0.0;
  std::vector<LitDirection> other_lights;
  Eigen::Vector3d to_camera, background, observed;
  double clip_level = kNoClip;
};

}  // namespace lumitree
