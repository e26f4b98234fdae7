// The residuals of a leaf's observations under its Phong model (seed 3.3.3, eq. 3.10):
//
//   model(w) = background + sum_k colour_k * cos^n_k(angle(w, centre_k))
//   residual = sqrt(weight) * (model(w) - observed)        per channel
//
// minimised over the background (3), and per lobe the centre (2), log n (1) and colour (3). The
// seed's Gauss-Helmert iteration becomes Levenberg-Marquardt (Ceres' TinySolver: the problem has
// 9 or 15 parameters and ~50 observations, where the general Solver's set-up costs ~10x the
// solve); its "Matrix is not of full rank" becomes LM's damping. Bounds are applied after each
// solve (n clamped to [1, 2e4], colours and background at >= 0) and the Huber loss by
// iteratively reweighted least squares. Parameterisation, chosen so that derivatives stay finite:
//  * centre_k = normalize(e3 + a e1 + b e2) in a frame (e1, e2, e3) about the initial centre: a
//    smooth map, no acos/atan, and the normalised vector has length >= 1 before normalising;
//  * n = exp(log_n): the exponent spans 1..1e4, so steps are relative, and n stays positive;
//  * cos^n as exp(n log c) (appearance/phong_lobe.h).
// A clipped observation (a saturated plateau, seed fig. 3.6) says only "at least this bright":
// its residual is min(model - observed, 0).
#pragma once

#include <ceres/jet.h>

#include <array>
#include <cmath>
#include <vector>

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

// The model colour in direction `dir`, given each lobe's centre (unit) and exponent.
template <typename T, int kLobes>
void PhongModel(const std::array<Eigen::Matrix<T, 3, 1>, kLobes>& centre,
                const std::array<T, kLobes>& exponent, const T* const* colour,
                const Eigen::Vector3d& dir, const T* bg, T* model) {
  for (int ch = 0; ch < 3; ++ch) model[ch] = bg[ch];
  for (int k = 0; k < kLobes; ++k) {
    const T c = centre[k].dot(dir.cast<T>());
    const T f = PhongFalloff(c, exponent[k]);
    for (int ch = 0; ch < 3; ++ch) model[ch] += colour[k][ch] * f;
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

// All residuals of a leaf under a K-lobe model, as one functor over the packed parameter vector
// [background(3), then per lobe a, b, log_n, r, g, b] (3 + 6K values): the form ceres::TinySolver
// takes. `weight` (optional, per observation) is the IRLS weight that implements the Huber loss.
template <int kLobes>
struct LeafResiduals {
  static constexpr int kParameters = 3 + 6 * kLobes;
  static constexpr int NUM_PARAMETERS = kParameters;   // TinySolver's names
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  using Scalar = double;

  const std::vector<PhongObservation>* observations = nullptr;
  const std::vector<double>* irls_weight = nullptr;
  std::array<LobeFrame, kLobes> frames;

  int NumResiduals() const { return 3 * static_cast<int>(observations->size()); }

  // The same residuals as a Ceres cost function of one parameter block (for ceres::Problem).
  template <typename T>
  bool operator()(T const* const* x, T* residual) const {
    return (*this)(x[0], residual);
  }

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    using std::exp;
    // Per lobe once, not per observation: the centre direction, the exponent, the colour.
    std::array<Eigen::Matrix<T, 3, 1>, kLobes> centre;
    std::array<T, kLobes> exponent;
    const T* colour[kLobes];
    for (int k = 0; k < kLobes; ++k) {
      centre[k] = LobeCentre(frames[k], x + 3 + 6 * k);
      exponent[k] = exp(x[3 + 6 * k + 2]);
      colour[k] = x + 3 + 6 * k + 3;
    }
    for (size_t i = 0; i < observations->size(); ++i) {
      const PhongObservation& o = (*observations)[i];
      T model[3];
      PhongModel<T, kLobes>(centre, exponent, colour, o.dir, x, model);
      o.Residual(model, residual + 3 * i);
      if (irls_weight) {
        const T w = T(std::sqrt((*irls_weight)[i]));
        for (int c = 0; c < 3; ++c) residual[3 * i + c] *= w;
      }
    }
    return true;
  }
};

}  // namespace lumitree
