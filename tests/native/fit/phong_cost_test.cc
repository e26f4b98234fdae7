#include "fit/phong_cost.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cmath>

namespace lumitree {
namespace {

TEST(PhongResidual, HandComputedValues) {
  // Background (0.1, 0.2, 0.3), lobe centred on the frame axis (ab = 0), n = 2, colour 1: at 60 deg
  // from the centre cos = 0.5, cos^2 = 0.25, model = bg + 0.25. Observed 0.5, weight 4 (sqrt 2):
  // residual = 2 * (0.35 - 0.5, 0.45 - 0.5, 0.55 - 0.5) = (-0.3, -0.1, 0.1).
  const std::array<LobeFrame, 1> frames = {LobeFrame::About(Eigen::Vector3d::UnitZ())};
  const Eigen::Vector3d dir(std::sin(M_PI / 3), 0.0, 0.5);
  PhongObservation o{dir, Eigen::Vector3d::Constant(0.5), 2.0, false};
  const double bg[3] = {0.1, 0.2, 0.3}, ab[2] = {0, 0}, log_n[1] = {std::log(2.0)}, col[3] = {1, 1, 1};
  double r[3];
  PhongResidual<1>{o, frames}(bg, ab, log_n, col, r);
  EXPECT_NEAR(r[0], -0.3, 1e-12);
  EXPECT_NEAR(r[1], -0.1, 1e-12);
  EXPECT_NEAR(r[2], 0.1, 1e-12);
  // Clipped: "at least 0.5" is only violated by being darker.
  o.clipped = true;
  PhongResidual<1>{o, frames}(bg, ab, log_n, col, r);
  EXPECT_NEAR(r[0], -0.3, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  // Behind the lobe (cos < 0): no lobe light at all, for any exponent.
  PhongObservation back{-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(), 1.0, false};
  const double huge_n[1] = {std::log(1e4)};
  PhongResidual<1>{back, frames}(bg, ab, huge_n, col, r);
  EXPECT_DOUBLE_EQ(r[0], 0.1);
}

TEST(PhongResidual, TwoLobesAddUp) {
  const std::array<LobeFrame, 2> frames = {LobeFrame::About(Eigen::Vector3d::UnitZ()),
                                           LobeFrame::About(Eigen::Vector3d::UnitX())};
  PhongObservation o{Eigen::Vector3d(1, 0, 1).normalized(), Eigen::Vector3d::Zero(), 1.0, false};
  const double bg[3] = {0, 0, 0}, ab[2] = {0, 0}, ln1[1] = {0.0}, c0[3] = {1, 0, 0}, c1[3] = {0, 1, 0};
  double r[3];
  PhongResidual<2>{o, frames}(bg, ab, ln1, c0, ab, ln1, c1, r);
  EXPECT_NEAR(r[0], std::sqrt(0.5), 1e-12);  // cos 45 deg, n = 1
  EXPECT_NEAR(r[1], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
}

// Analytic (autodiff) Jacobians against numeric ones, two ways:
//  * ceres::GradientChecker with its defaults, at relative precision 1e-6;
//  * the same functor under ceres::NumericDiffCostFunction<RIDDERS>, compared entry by entry to
//    1e-6 relative (plus 1e-9 absolute for entries that are 0).
// Ridders' initial step is set to 1e-4 relative (default 1e-2): measured here, with the default
// both GradientChecker and NumericDiffCostFunction<RIDDERS> returned derivatives of exactly 0 for
// the centre of an n = 1e4 lobe, while forward and central differences at steps 1e-9..1e-5 agreed
// with autodiff to 1e-6. Parameters are chosen off the lobe's horizon (cos > 0 after the centre
// offset): cos^n is clamped at 0 there, a real kink no derivative check can pass.
template <typename Functor, int... Sizes>
void ExpectGradientsMatch(const Functor& functor, std::vector<const double*> given,
                          const char* what, bool checker_ok) {
  constexpr int sizes[] = {Sizes...};
  std::vector<std::vector<double>> storage;
  std::vector<const double*> params;
  for (size_t b = 0; b < given.size(); ++b) storage.emplace_back(given[b], given[b] + sizes[b]);
  for (auto& v : storage) params.push_back(v.data());
  ceres::AutoDiffCostFunction<Functor, 3, Sizes...> autodiff(new Functor(functor));
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  if (checker_ok) {
    const ceres::NumericDiffOptions& numeric = options;
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(&autodiff, no_manifolds, numeric);
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params.data(), 1e-6, &results)) << what << ": " << results.error_log;
  }
  ceres::NumericDiffCostFunction<Functor, ceres::RIDDERS, 3, Sizes...> numeric(
      new Functor(functor), ceres::TAKE_OWNERSHIP, 3, options);
  std::vector<std::vector<double>> ja, jn;
  std::vector<double*> pa, pn;
  for (int s : sizes) {
    ja.emplace_back(3 * s);
    jn.emplace_back(3 * s);
  }
  for (size_t b = 0; b < ja.size(); ++b) {
    pa.push_back(ja[b].data());
    pn.push_back(jn[b].data());
  }
  double ra[3], rn[3];
  ASSERT_TRUE(autodiff.Evaluate(params.data(), ra, pa.data()));
  ASSERT_TRUE(numeric.Evaluate(params.data(), rn, pn.data()));
  for (size_t b = 0; b < ja.size(); ++b) {
    for (size_t k = 0; k < ja[b].size(); ++k) {
      EXPECT_NEAR(ja[b][k], jn[b][k], 1e-6 * std::abs(jn[b][k]) + 1e-9)
          << what << ": block " << b << " entry " << k;
    }
  }
}

TEST(PhongResidual, GradientCheckAcrossExponentsAndAngles) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  const std::array<LobeFrame, 1> frames = {LobeFrame::About(axis)};
  const LobeFrame& f = frames[0];
  struct Case {
    double n;
    double angle_rad;  // observation angle from the lobe centre
    const char* what;
    bool checker_ok;  // all true now; kept so a future case can opt out with a reason
  };
  const Case cases[] = {
      {1.0, 0.3, "n 1", true},
      {30.0, 0.15, "n 30", true},
      {1e4, 0.008, "n 1e4 near its half width", true},
      {1e4, 0.0005, "n 1e4 at the peak", true},
      {1.0, M_PI / 2 - 1e-3, "grazing: cos = 1e-3", true},
      {5.0, M_PI / 2 - 0.05, "near grazing, n 5", true},
  };
  for (const Case& c : cases) {
    const Eigen::Vector3d dir = std::cos(c.angle_rad) * f.e3 + std::sin(c.angle_rad) * (0.6 * f.e1 + 0.8 * f.e2);
    PhongObservation o{dir, Eigen::Vector3d(0.4, 0.5, 0.6), 1.5, false};
    // Offsets away from 0 so that the centre parameters matter in both directions.
    double bg[3] = {0.1, 0.2, 0.3}, ab[2] = {1e-3, 2e-3}, log_n[1] = {std::log(c.n)};
    double col[3] = {0.7, 0.5, 0.2};
    ExpectGradientsMatch<PhongResidual<1>, 3, 2, 1, 3>(PhongResidual<1>{o, frames},
                                                       {bg, ab, log_n, col}, c.what, c.checker_ok);
  }
  // Two lobes, one sharp, one broad.
  const std::array<LobeFrame, 2> two = {LobeFrame::About(axis), LobeFrame::About(Eigen::Vector3d(1, 1, 1).normalized())};
  PhongObservation o{(axis + Eigen::Vector3d(0.01, 0, 0)).normalized(), Eigen::Vector3d(1, 1, 1), 1.0, false};
  double bg[3] = {0.1, 0.1, 0.1}, ab[2] = {1e-3, 2e-3}, ab_b[2] = {-2e-3, 1e-3};
  double ln_a[1] = {std::log(300.0)};
  double ln_b[1] = {std::log(2.0)}, ca[3] = {1, 1, 1}, cb[3] = {0.2, 0.3, 0.4};
  ExpectGradientsMatch<PhongResidual<2>, 3, 2, 1, 3, 2, 1, 3>(
      PhongResidual<2>{o, two}, {bg, ab, ln_a, ca, ab_b, ln_b, cb}, "two lobes", true);
  // The clipped (one-sided) residual, on its active side.
  PhongObservation clipped{axis, Eigen::Vector3d(2, 2, 2), 1.0, true};
  double ab1[2] = {1e-3, -1e-3}, ln1[1] = {std::log(50.0)}, c1[3] = {0.5, 0.5, 0.5};
  ExpectGradientsMatch<PhongResidual<1>, 3, 2, 1, 3>(PhongResidual<1>{clipped, {frames[0]}},
                                                     {bg, ab1, ln1, c1}, "clipped", true);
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
