// The residuals of a leaf's observations under its Phong model (the thesis, §3.3.3, eq. 3.10):
//
//   model(w) = background + sum_k colour_k * cos^n_k(angle(w, centre_k))
//   residual = sqrt(weight) * (model(w) - observed)        per channel
//
// minimised over the background (3), and per lobe the centre (2), log n (1) and colour (3). The
// thesis's Gauss-Helmert iteration becomes Levenberg-Marquardt (Ceres' TinySolver: the problem has
// 9 or 15 parameters and ~50 observations, where the general Solver's set-up costs ~10x the
// solve); its "Matrix is not of full rank" becomes LM's damping. Bounds are applied after each
// solve (n clamped to fit/bounds.h's range, colours and background at >= 0) and the Huber loss by
// iteratively reweighted least squares. Parameterisation, chosen so that derivatives stay finite:
//  * centre_k = normalize(e3 + a e1 + b e2) in a frame (e1, e2, e3) about the initial centre: a
//    smooth map, no acos/atan, and the normalised vector has length >= 1 before normalising;
//  * n = exp(log_n): the exponent spans 1..1e4, so steps are relative, and n stays positive;
//  * cos^n as exp(n log c) (appearance/phong_lobe.h).
// A clipped observation (a saturated plateau, the thesis, fig. 3.6) says only "at least this
// bright": its residual is min(model - observed, 0).
#pragma once

#include <ceres/cost_function.h>
#include <ceres/jet.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <vector>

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

// Where each parameter of a leaf fit lives in its packed vector x: the background (3), then per
// lobe its centre's tangent offset a, b, its log n and its colour r, g, b (3 + 6K values).
struct LeafLayout {
  static constexpr int kBackground = 0;
  static constexpr int Lobe(int k) { return 3 + 6 * k; }  // lobe k's first value
  static constexpr int kTangent = 0;                      // within a lobe: a, b
  static constexpr int kLogExponent = 2;
  static constexpr int kRgb = 3;
  static constexpr int Size(int lobes) { return 3 + 6 * lobes; }
};

// All residuals of a leaf under a K-lobe model, as one functor over the packed parameter vector
// of LeafLayout: the form ceres::TinySolver takes. `weight` (optional, per observation) is the IRLS
// weight that implements the Huber loss.
template <int kLobes>
struct LeafResiduals {
  static constexpr int kParameters = LeafLayout::Size(kLobes);
  static constexpr int NUM_PARAMETERS = kParameters;  // TinySolver's names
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

  // TinySolver's form: residuals and, when `jacobian` is not null, the analytic Jacobian in
  // column-major order (3m x kParameters). Same values as the templated form below (the tests
  // compare the two entry by entry, and against numeric differences): the fit spends its time
  // here, and Jets of 9-15 derivatives through exp/log cost ~2x the closed form.
  bool operator()(const double* x, double* residual, double* jacobian) const {
    const int m = NumResiduals();
    return Evaluate(x, residual, jacobian, /*row_stride=*/1, /*column_stride=*/m);
  }

  // Residuals and the analytic Jacobian J(row, p) at jacobian[row * row_stride + p *
  // column_stride] (TinySolver: column-major; ceres::CostFunction: row-major). For lobe k with
  // v = e3 + a e1 + b e2, u = v / |v|, c = u . w, n = exp(s) and f = exp(n ln c):
  //   dc/da = (w . e1 - c a / |v|) / |v|,  dc/db = (w . e2 - c b / |v|) / |v|   (u . e1 = a / |v|)
  //   df/dc = n f / c,  df/ds = n f ln c;   f = 0 (and every derivative 0) where c <= kMinLobeCos.
  bool Evaluate(const double* x, double* residual, double* jacobian, int row_stride,
                int column_stride) const {
    const std::array<LobeGeometry, kLobes> lobe = Geometry(x);
    auto J = [&](int row, int p) -> double& {
      return jacobian[row * row_stride + p * column_stride];
    };
    for (size_t i = 0; i < observations->size(); ++i) {
      const PhongObservation& o = (*observations)[i];
      const double s = o.sqrt_weight * (irls_weight ? std::sqrt((*irls_weight)[i]) : 1.0);
      const Falloffs f = FalloffsAt(lobe, o.dir);
      for (int ch = 0; ch < 3; ++ch) {
        const int row = 3 * static_cast<int>(i) + ch;
        double model = x[LeafLayout::kBackground + ch];
        for (int k = 0; k < kLobes; ++k)
          model += x[LeafLayout::Lobe(k) + LeafLayout::kRgb + ch] * f.f[k];
        double r = model - o.rgb[ch];
        // A clipped observation on its inactive side: residual and derivatives 0.
        const bool active = !(o.clipped && r > 0.0);
        residual[row] = active ? s * r : 0.0;
        if (!jacobian) continue;
        const double g = active ? s : 0.0;
        for (int p = 0; p < 3; ++p) J(row, LeafLayout::kBackground + p) = p == ch ? g : 0.0;
        for (int k = 0; k < kLobes; ++k) {
          const int base = LeafLayout::Lobe(k);
          const double colour = x[base + LeafLayout::kRgb + ch];
          J(row, base + LeafLayout::kTangent) = g * colour * f.df_da[k];
          J(row, base + LeafLayout::kTangent + 1) = g * colour * f.df_db[k];
          J(row, base + LeafLayout::kLogExponent) = g * colour * f.df_ds[k];
          for (int q = 0; q < 3; ++q)
            J(row, base + LeafLayout::kRgb + q) = q == ch ? g * f.f[k] : 0.0;
        }
      }
    }
    return true;
  }

  // What Evaluate needs of lobe k once per call, not per observation.
  struct LobeGeometry {
    Eigen::Vector3d u;  // unit centre direction
    double inv_norm, a, b, n;
  };
  std::array<LobeGeometry, kLobes> Geometry(const double* x) const {
    std::array<LobeGeometry, kLobes> lobe;
    for (int k = 0; k < kLobes; ++k) {
      const double* p = x + LeafLayout::Lobe(k);
      const double a = p[LeafLayout::kTangent], b = p[LeafLayout::kTangent + 1];
      const Eigen::Vector3d v = frames[k].e3 + a * frames[k].e1 + b * frames[k].e2;
      lobe[k].inv_norm = 1.0 / v.norm();
      lobe[k].u = v * lobe[k].inv_norm;
      lobe[k].a = a;
      lobe[k].b = b;
      lobe[k].n = std::exp(p[LeafLayout::kLogExponent]);
    }
    return lobe;
  }

  // Per lobe, the falloff f towards `dir` and its derivatives in (a, b, s).
  struct Falloffs {
    std::array<double, kLobes> f, df_da, df_db, df_ds;
  };
  Falloffs FalloffsAt(const std::array<LobeGeometry, kLobes>& lobe,
                      const Eigen::Vector3d& dir) const {
    Falloffs out;
    for (int k = 0; k < kLobes; ++k) {
      const LobeGeometry& l = lobe[k];
      const double c = l.u.dot(dir);
      if (c <= kMinLobeCos) {
        out.f[k] = out.df_da[k] = out.df_db[k] = out.df_ds[k] = 0.0;
        continue;
      }
      const double log_c = std::log(c);
      out.f[k] = std::exp(l.n * log_c);
      const double df_dc = l.n * out.f[k] / c;
      out.df_da[k] = df_dc * (dir.dot(frames[k].e1) - c * l.a * l.inv_norm) * l.inv_norm;
      out.df_db[k] = df_dc * (dir.dot(frames[k].e2) - c * l.b * l.inv_norm) * l.inv_norm;
      out.df_ds[k] = l.n * out.f[k] * log_c;
    }
    return out;
  }

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    using std::exp;
    // Per lobe once, not per observation: the centre direction, the exponent, the colour.
    std::array<Eigen::Matrix<T, 3, 1>, kLobes> centre;
    std::array<T, kLobes> exponent;
    const T* colour[kLobes];
    for (int k = 0; k < kLobes; ++k) {
      centre[k] = LobeCentre(frames[k], x + LeafLayout::Lobe(k) + LeafLayout::kTangent);
      exponent[k] = exp(x[LeafLayout::Lobe(k) + LeafLayout::kLogExponent]);
      colour[k] = x + LeafLayout::Lobe(k) + LeafLayout::kRgb;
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

// LeafResiduals with its analytic Jacobian as a ceres::CostFunction of one parameter block
// (the bounded solve, and the gradient checks).
template <int kLobes>
class LeafCostFunction : public ceres::CostFunction {
 public:
  explicit LeafCostFunction(const LeafResiduals<kLobes>& f) : f_(f) {
    mutable_parameter_block_sizes()->push_back(LeafResiduals<kLobes>::kParameters);
    set_num_residuals(f_.NumResiduals());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    double* jacobian = jacobians ? jacobians[0] : nullptr;
    return f_.Evaluate(parameters[0], residuals, jacobian,
                       /*row_stride=*/LeafResiduals<kLobes>::kParameters, /*column_stride=*/1);
  }

 private:
  LeafResiduals<kLobes> f_;
};

}  // namespace lumitree
