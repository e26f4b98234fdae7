// The residual of one light-field sample under a material's specular lobe (scene/material_fit.h):
// the observed colour against the leaf's background plus the lobe of every light the leaf sees,
// both compressed by log(1 + x). Highlights are far brighter than anything else (a mirror's is
// 20 times the white point here); uncompressed, a Huber loss treats their cores as outliers and
// the fit follows the peak's height instead of the highlight's extent, which is what an image
// shows once it saturates. Measured at 256 px, highlight PSNR of global: sharp_highlight 9.36 ->
// 9.76 dB, glossy_spheres 23.82 -> 23.93 dB, two_lights 24.64 -> 24.62 dB. The parameters are
// the exponent's logarithm (so that one step means the same from n = 1 to 10^4, and n stays
// positive) and the specular colour.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "appearance/specular_lobe.h"

namespace lumitree {

struct SpecularSampleCost {
  SpecularSampleCost(LobeShape shape, const Eigen::Vector3d& normal, std::vector<Eigen::Vector3d> to_lights,
                     const Eigen::Vector3d& to_camera, const Eigen::Vector3d& background,
                     const Eigen::Vector3d& observed)
      : shape(shape), normal(normal), to_lights(std::move(to_lights)), to_camera(to_camera),
        background(background), observed(observed) {}

  template <typename T>
  bool operator()(const T* log_exponent, const T* specular_rgb, T* r) const {
    using std::exp;
    const T exponent = exp(log_exponent[0]);
    const T n[3] = {T(normal.x()), T(normal.y()), T(normal.z())};
    const T v[3] = {T(to_camera.x()), T(to_camera.y()), T(to_camera.z())};
    T falloff(0.0);
    for (const Eigen::Vector3d& l : to_lights) {
      const T lt[3] = {T(l.x()), T(l.y()), T(l.z())};
      falloff += SpecularFalloff(shape, n, lt, v, exponent);
    }
    using std::log1p;
    for (int c = 0; c < 3; ++c) {
      r[c] = T(std::log1p(std::max(observed[c], 0.0))) -
             log1p(T(std::max(background[c], 0.0)) + specular_rgb[c] * falloff);
    }
    return true;
  }

  LobeShape shape;
  Eigen::Vector3d normal;
  std::vector<Eigen::Vector3d> to_lights;
  Eigen::Vector3d to_camera, background, observed;
};

}  // namespace lumitree
