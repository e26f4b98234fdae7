// The residual of one observation under the Phong model of a leaf (seed 3.3.3, eq. 3.10):
//
//   model(w) = background + sum_k colour_k * cos^n_k(angle(w, centre_k))
//   residual = sqrt(weight) * (model(w) - observed)        per channel
//
// minimised over the background (3), and per lobe the centre (2), log n (1) and colour (3). The
// seed's Gauss-Helmert iteration becomes Levenberg-Marquardt in Ceres; its "Matrix is not of full
// rank" becomes LM's damping. Parameterisation, chosen so that derivatives stay finite:
//  * centre_k = normalize(e3 + a e1 + b e2) in a frame (e1, e2, e3) about the initial centre: a
//    smooth map, no acos/atan, and the normalised vector has length >= 1 before normalising;
//  * n = exp(log_n): the exponent spans 1..1e4, so steps are relative, and n stays positive;
//  * cos^n as exp(n log c) (appearance/phong_lobe.h).
// A clipped observation (a saturated plateau, seed fig. 3.6) says only "at least this bright":
// its residual is min(model - observed, 0).
#pragma once

#include <ceres/ceres.h>

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "appearance/phong_lobe.h"

namespace lumitree {

struct LobeFrame {
  Eigen::Vector3d e1, e2, e3;  // orthonormal, e3 = initial centre
  static LobeFrame About(const Eigen::Vector3d& centre);
};

// Centre direction from the 2 centre parameters.
template <typename T>
Eigen::Matrix<T, 3, 1> LobeCentre(const LobeFrame& f, const T* ab) {
  Eigen::Matrix<T, 3, 1> v = f.e3.cast<T>() + ab[0] * f.e1.cast<T>() + ab[1] * f.e2.cast<T>();
  return v / v.norm();  // |v| >= 1: e3 is orthogonal to e1, e2
}

// Parameter blocks: background[3], then per lobe ab[2], log_n[1], colour[3].
template <int kLobes>
struct PhongResidual;

template <typename T, int kLobes>
void PhongModel(const std::array<LobeFrame, kLobes>& frames, const Eigen::Vector3d& dir,
                const T* bg, const T* const* lobe_params, T* model) {
  using std::exp;
  for (int ch = 0; ch < 3; ++ch) model[ch] = bg[ch];
  for (int k = 0; k < kLobes; ++k) {
    const Eigen::Matrix<T, 3, 1> centre = LobeCentre(frames[k], lobe_params[3 * k]);
    const T c = centre.dot(dir.cast<T>());
    const T f = PhongFalloff(c, exp(lobe_params[3 * k + 1][0]));
    for (int ch = 0; ch < 3; ++ch) model[ch] += lobe_params[3 * k + 2][ch] * f;
  }
}

struct PhongObservation {
  Eigen::Vector3d dir, rgb;
  double sqrt_weight = 1.0;
  bool clipped = false;

  template <typename T>
  void Residual(const T* model, T* residual) const {
    for (int ch = 0; ch < 3; ++ch) {
      T r = model[ch] - T(rgb[ch]);
      if (clipped && r > T(0.0)) r = T(0.0);
      residual[ch] = T(sqrt_weight) * r;
    }
  }
};

template <>
struct PhongResidual<1> {
  PhongObservation o;
  std::array<LobeFrame, 1> frames;
  template <typename T>
  bool operator()(const T* bg, const T* ab, const T* log_n, const T* colour, T* residual) const {
    const T* lobe[3] = {ab, log_n, colour};
    T model[3];
    PhongModel<T, 1>(frames, o.dir, bg, lobe, model);
    o.Residual(model, residual);
    return true;
  }
  static ceres::CostFunction* Create(const PhongObservation& o, const std::array<LobeFrame, 1>& f) {
    return new ceres::AutoDiffCostFunction<PhongResidual, 3, 3, 2, 1, 3>(new PhongResidual{o, f});
  }
};

template <>
struct PhongResidual<2> {
  PhongObservation o;
  std::array<LobeFrame, 2> frames;
  template <typename T>
  bool operator()(const T* bg, const T* ab0, const T* log_n0, const T* colour0, const T* ab1,
                  const T* log_n1, const T* colour1, T* residual) const {
    const T* lobe[6] = {ab0, log_n0, colour0, ab1, log_n1, colour1};
    T model[3];
    PhongModel<T, 2>(frames, o.dir, bg, lobe, model);
    o.Residual(model, residual);
    return true;
  }
  static ceres::CostFunction* Create(const PhongObservation& o, const std::array<LobeFrame, 2>& f) {
    return new ceres::AutoDiffCostFunction<PhongResidual, 3, 3, 2, 1, 3, 2, 1, 3>(
        new PhongResidual{o, f});
  }
};

}  // namespace lumitree
