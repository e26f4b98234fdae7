#include "fit/phong_cost.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cmath>

namespace lumitree {
namespace {

// Packs [bg, a, b, log_n, colour] for one lobe.
std::vector<double> Pack1(const double* bg, double a, double b, double n, const double* col) {
  return {bg[0], bg[1], bg[2], a, b, std::log(n), col[0], col[1], col[2]};
}

template <int K>
std::vector<double> Residuals(const std::vector<PhongObservation>& obs,
                              const std::array<LobeFrame, K>& frames, const std::vector<double>& x,
                              const std::vector<double>* irls = nullptr) {
  LeafResiduals<K> f;
  f.observations = &obs;
  f.irls_weight = irls;
  f.frames = frames;
  std::vector<double> r(f.NumResiduals());
  f(x.data(), r.data());
  return r;
}

TEST(LeafResiduals, HandComputedValues) {
  // Background (0.1, 0.2, 0.3), lobe centred on the frame axis (a = b = 0), n = 2, colour 1: at 60
  // deg from the centre cos = 0.5, cos^2 = 0.25, model = bg + 0.25. Observed 0.5, sqrt weight 2:
  // residual = 2 * (0.35 - 0.5, 0.45 - 0.5, 0.55 - 0.5) = (-0.3, -0.1, 0.1).
  const std::array<LobeFrame, 1> frames = {LobeFrame::About(Eigen::Vector3d::UnitZ())};
  const Eigen::Vector3d dir(std::sin(M_PI / 3), 0.0, 0.5);
  const double bg[3] = {0.1, 0.2, 0.3}, col[3] = {1, 1, 1};
  const auto x = Pack1(bg, 0, 0, 2.0, col);
  std::vector<PhongObservation> obs = {{dir, Eigen::Vector3d::Constant(0.5), 2.0, false}};
  auto r = Residuals<1>(obs, frames, x);
  EXPECT_NEAR(r[0], -0.3, 1e-12);
  EXPECT_NEAR(r[1], -0.1, 1e-12);
  EXPECT_NEAR(r[2], 0.1, 1e-12);
  // Clipped: "at least 0.5" is only violated by being darker.
  obs[0].clipped = true;
  r = Residuals<1>(obs, frames, x);
  EXPECT_NEAR(r[0], -0.3, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  // IRLS weight 0.25 scales the residual by 0.5.
  obs[0].clipped = false;
  const std::vector<double> w = {0.25};
  r = Residuals<1>(obs, frames, x, &w);
  EXPECT_NEAR(r[0], -0.15, 1e-12);
  // Behind the lobe (cos < 0): no lobe light at all, for any exponent.
  obs = {{-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(), 1.0, false}};
  r = Residuals<1>(obs, frames, Pack1(bg, 0, 0, 1e4, col));
  EXPECT_DOUBLE_EQ(r[0], 0.1);
}

TEST(LeafResiduals, TwoLobesAddUp) {
  const std::array<LobeFrame, 2> frames = {LobeFrame::About(Eigen::Vector3d::UnitZ()),
                                           LobeFrame::About(Eigen::Vector3d::UnitX())};
  const std::vector<PhongObservation> obs = {
      {Eigen::Vector3d(1, 0, 1).normalized(), Eigen::Vector3d::Zero(), 1.0, false}};
  const std::vector<double> x = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0};  // n = 1 (log 0)
  const auto r = Residuals<2>(obs, frames, x);
  EXPECT_NEAR(r[0], std::sqrt(0.5), 1e-12);  // cos 45 deg, n = 1
  EXPECT_NEAR(r[1], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
}

// LeafResiduals as a Ceres cost function with one parameter block.
template <int K>
struct AsCost {
  LeafResiduals<K> f;
  template <typename T>
  bool operator()(T const* const* p, T* r) const {
    return f(p[0], r);
  }
};

// Autodiff against numeric Jacobians: ceres::GradientChecker at relative precision 1e-6, and the
// same functor under DynamicNumericDiffCostFunction<RIDDERS> compared entry by entry (1e-6
// relative + 1e-9 absolute). Ridders' initial step is 1e-4 relative (default 1e-2): measured
// here, with the default both returned derivatives of exactly 0 for the centre of an n = 1e4
// lobe, while forward and central differences at steps 1e-9..1e-5 agreed with autodiff to 1e-6.
// Parameter vectors must not be const (numeric differentiation perturbs them in place), and lie
// off the lobe's horizon (cos > 0 after the centre offset), where cos^n clamped at 0 has a kink.
template <int K>
void ExpectGradientsMatch(const std::vector<PhongObservation>& obs,
                          const std::array<LobeFrame, K>& frames, std::vector<double> x,
                          const char* what) {
  AsCost<K> adapter;
  adapter.f.observations = &obs;
  adapter.f.frames = frames;
  const int m = adapter.f.NumResiduals();
  ceres::DynamicAutoDiffCostFunction<AsCost<K>, 16> autodiff(new AsCost<K>(adapter));
  autodiff.AddParameterBlock(LeafResiduals<K>::kParameters);
  autodiff.SetNumResiduals(m);
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  const double* params[1] = {x.data()};
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker checker(&autodiff, no_manifolds, options);
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << what << ": " << results.error_log;
  ceres::DynamicNumericDiffCostFunction<AsCost<K>, ceres::RIDDERS> numeric(
      new AsCost<K>(adapter), ceres::TAKE_OWNERSHIP, options);
  numeric.AddParameterBlock(LeafResiduals<K>::kParameters);
  numeric.SetNumResiduals(m);
  std::vector<double> ja(m * x.size()), jn(m * x.size()), ra(m), rn(m);
  double* pa[1] = {ja.data()};
  double* pn[1] = {jn.data()};
  ASSERT_TRUE(autodiff.Evaluate(params, ra.data(), pa));
  ASSERT_TRUE(numeric.Evaluate(params, rn.data(), pn));
  for (size_t k = 0; k < ja.size(); ++k) {
    EXPECT_NEAR(ja[k], jn[k], 1e-6 * std::abs(jn[k]) + 1e-9) << what << ": entry " << k;
  }
  // The analytic Jacobian the fit uses (LeafCostFunction, row-major here): the gradient checker,
  // and autodiff entry by entry. Both evaluate the same closed form in a different order, so
  // they agree to rounding. exp(n ln c) turns a rounding of c into a relative error of about
  // n * 1e-16 (measured: 2.3e-12 at n = 1e4), hence the tolerance 1e-15 * (1 + n) relative.
  double n_max = 1.0;
  for (int k = 0; k < K; ++k) n_max = std::max(n_max, std::exp(x[3 + 6 * k + 2]));
  const double rel = 1e-15 * (1.0 + n_max);
  LeafCostFunction<K> analytic(adapter.f);
  ceres::GradientChecker analytic_checker(&analytic, no_manifolds, options);
  EXPECT_TRUE(analytic_checker.Probe(params, 1e-6, &results))
      << what << " (analytic): " << results.error_log;
  std::vector<double> jl(m * x.size()), rl(m);
  double* pl[1] = {jl.data()};
  ASSERT_TRUE(analytic.Evaluate(params, rl.data(), pl));
  for (int k = 0; k < m; ++k)
    EXPECT_NEAR(rl[k], ra[k], rel * std::abs(ra[k]) + 1e-14) << what << ": residual " << k;
  for (size_t k = 0; k < ja.size(); ++k) {
    EXPECT_NEAR(jl[k], ja[k], rel * std::abs(ja[k]) + 1e-14) << what << " (analytic): entry " << k;
  }
  // TinySolver's form is the same Jacobian, column-major.
  std::vector<double> jc(m * x.size()), rc(m);
  ASSERT_TRUE(adapter.f(x.data(), rc.data(), jc.data()));
  const int p = static_cast<int>(x.size());
  for (int row = 0; row < m; ++row) {
    for (int col = 0; col < p; ++col) EXPECT_EQ(jc[col * m + row], jl[row * p + col]) << what;
  }
}

TEST(LeafResiduals, GradientCheckAcrossExponentsAndAngles) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  const std::array<LobeFrame, 1> frames = {LobeFrame::About(axis)};
  const LobeFrame& f = frames[0];
  struct Case {
    double n;
    double angle_rad;  // observation angle from the lobe centre
    const char* what;
  };
  const Case cases[] = {
      {1.0, 0.3, "n 1"},
      {30.0, 0.15, "n 30"},
      {1e4, 0.008, "n 1e4 near its half width"},
      {1e4, 0.0005, "n 1e4 at the peak"},
      {1.0, M_PI / 2 - 1e-3, "grazing: cos = 1e-3"},
      {5.0, M_PI / 2 - 0.05, "near grazing, n 5"},
  };
  const double bg[3] = {0.1, 0.2, 0.3}, col[3] = {0.7, 0.5, 0.2};
  for (const Case& c : cases) {
    const Eigen::Vector3d dir =
        std::cos(c.angle_rad) * f.e3 + std::sin(c.angle_rad) * (0.6 * f.e1 + 0.8 * f.e2);
    // Two observations, one clipped (on its active side: observed brighter than the model).
    const std::vector<PhongObservation> obs = {{dir, Eigen::Vector3d(0.4, 0.5, 0.6), 1.5, false},
                                               {dir, Eigen::Vector3d(2, 2, 2), 1.0, true}};
    ExpectGradientsMatch<1>(obs, frames, Pack1(bg, 1e-3, 2e-3, c.n, col), c.what);
  }
  // Two lobes, one sharp, one broad.
  const std::array<LobeFrame, 2> two = {LobeFrame::About(axis),
                                        LobeFrame::About(Eigen::Vector3d(1, 1, 1).normalized())};
  const std::vector<PhongObservation> obs = {
      {(axis + Eigen::Vector3d(0.01, 0, 0)).normalized(), Eigen::Vector3d(1, 1, 1), 1.0, false},
      {Eigen::Vector3d(1, 1, 0.8).normalized(), Eigen::Vector3d(0.5, 0.5, 0.5), 2.0, false}};
  ExpectGradientsMatch<2>(obs, two,
                          {0.1, 0.1, 0.1, 1e-3, 2e-3, std::log(300.0), 1, 1, 1, -2e-3, 1e-3,
                           std::log(2.0), 0.2, 0.3, 0.4},
                          "two lobes");
}

// The analytic cost with one Jacobian column wrong by `factor` (the first lobe's d/d log n).
class WrongExponentColumn final : public ceres::CostFunction {
 public:
  WrongExponentColumn(const LeafResiduals<1>& f, double factor) : inner_(f), factor_(factor) {
    set_num_residuals(inner_.num_residuals());
    *mutable_parameter_block_sizes() = inner_.parameter_block_sizes();
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    if (!inner_.Evaluate(p, r, j)) return false;
    const int column = LeafLayout::Lobe(0) + LeafLayout::kLogExponent;
    for (int row = 0; j && j[0] && row < num_residuals(); ++row)
      j[0][row * LeafResiduals<1>::kParameters + column] *= factor_;
    return true;
  }

 private:
  LeafCostFunction<1> inner_;
  double factor_;
};

// The gradient checks above can fail: at the same precision (1e-6 relative), a Jacobian with one
// column 1% off is rejected, and one exact to rounding (factor 1) passes.
TEST(LeafResiduals, GradientCheckRejectsAWrongJacobian) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  LeafResiduals<1> f;
  f.frames = {LobeFrame::About(axis)};
  const LobeFrame& fr = f.frames[0];
  const std::vector<PhongObservation> obs = {
      {(std::cos(0.15) * fr.e3 + std::sin(0.15) * fr.e1).normalized(),
       Eigen::Vector3d(0.4, 0.5, 0.6), 1.0, false}};
  f.observations = &obs;
  const double bg[3] = {0.1, 0.2, 0.3}, col[3] = {0.7, 0.5, 0.2};
  std::vector<double> x = Pack1(bg, 1e-3, 2e-3, 30.0, col);
  const double* params[1] = {x.data()};
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker::ProbeResults results;
  WrongExponentColumn exact(f, 1.0), wrong(f, 1.01);
  EXPECT_TRUE(ceres::GradientChecker(&exact, no_manifolds, options).Probe(params, 1e-6, &results))
      << results.error_log;
  EXPECT_FALSE(ceres::GradientChecker(&wrong, no_manifolds, options).Probe(params, 1e-6, &results));
  EXPECT_NE(results.error_log.find("Detected"), std::string::npos) << results.error_log;
}

TEST(PhongFalloff, FiniteForEveryInput) {
  for (double c : {-1.0, 0.0, 1e-300, 1e-12, 0.5, 1.0}) {
    for (double n : {1.0, 1e4, 2e4}) {
      const double f = PhongFalloff(c, n);
      EXPECT_TRUE(std::isfinite(f));
      EXPECT_GE(f, 0.0);
      EXPECT_LE(f, 1.0);
    }
  }
  EXPECT_DOUBLE_EQ(PhongFalloff(1.0, 1e4), 1.0);
}

}  // namespace
}  // namespace lumitree
