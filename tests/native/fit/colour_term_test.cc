// The colour term across a surfel (fit/colour_term.h) on the cases that break least squares: a
// real edge, pure noise, points along a line (rank-deficient), one or two samples, and highlight
// samples that the method's model left in the residuals.
#include "fit/colour_term.h"

#include <gtest/gtest.h>

#include <random>

namespace lumitree {
namespace {

constexpr double kVoxel = 0.02;

struct Samples {
  std::vector<Eigen::Vector3f> residual;
  std::vector<Eigen::Vector2f> uv;
};

// n samples spread evenly over the voxel, residual = slope * uv + Gaussian noise.
Samples Ramp(int n, const Eigen::Matrix<float, 3, 2>& slope, float noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-0.5f * kVoxel, 0.5f * kVoxel);
  std::normal_distribution<float> g(0.0f, 1.0f);
  Samples s;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2f uv(pos(rng), pos(rng));
    s.uv.push_back(uv);
    s.residual.push_back(slope * uv + noise * Eigen::Vector3f(g(rng), g(rng), g(rng)));
  }
  return s;
}

Eigen::Matrix<float, 3, 2> Slope() {
  Eigen::Matrix<float, 3, 2> m;
  m << 20.0f, 0.0f, 10.0f, -5.0f, 0.0f, 15.0f;  // radiance per metre: 0.4 across the voxel
  return m;
}

TEST(ColourTerm, AClearRampIsKeptAndRecovered) {
  const Samples s = Ramp(40, Slope(), 0.005f, 1);
  const ColourTermFit fit = FitColourTerm(s.residual, s.uv, kVoxel, {});
  ASSERT_TRUE(fit.selected);
  // Noise 0.005 over 40 samples spread over 0.02 m: slope error about 0.005 / (0.0058 * 6) ~ 0.15.
  EXPECT_LT((fit.rgb_per_m - Slope()).cwiseAbs().maxCoeff(), 1.0f);
}

TEST(ColourTerm, NoiseAloneIsNotAColourTerm) {
  int selected = 0;
  for (unsigned seed = 0; seed < 50; ++seed) {
    const Samples s = Ramp(30, Eigen::Matrix<float, 3, 2>::Zero(), 0.02f, seed);
    selected += FitColourTerm(s.residual, s.uv, kVoxel, {}).selected;
  }
  // The criterion's false-positive rate on pure noise: measured 1 of 50.
  std::printf("pure noise: %d of 50 leaves got a term\n", selected);
  EXPECT_LE(selected, 2);
}

// An edge a quarter voxel off the leaf's centre: the residuals are 0 on the larger side (the
// robust background is that side's colour) and -0.4 beyond. With the offset, the fitted ramp
// crosses half the step 0.12 voxel from the edge (measured; the robust weights hold the smaller
// side back). A slope through the leaf's position alone fits the larger side and is not kept, so
// the leaf shows one colour and its edge falls on the leaf's border, 0.25 voxel off.
TEST(ColourTerm, AnEdgeOffTheCentreIsFittedNearWhereItLies) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(-0.5f * kVoxel, 0.5f * kVoxel);
  std::normal_distribution<float> g(0.0f, 0.005f);
  const float edge_u = 0.25f * static_cast<float>(kVoxel), step = 0.4f;
  Samples s;
  for (int k = 0; k < 60; ++k) {
    s.uv.emplace_back(pos(rng), pos(rng));
    const float r = s.uv.back().x() > edge_u ? -step : 0.0f;
    s.residual.push_back(Eigen::Vector3f(r, 0.5f * r, 0.25f * r) +
                         Eigen::Vector3f(g(rng), g(rng), g(rng)));
  }
  const ColourTermFit with = FitColourTerm(s.residual, s.uv, kVoxel, {}, true);
  const ColourTermFit without = FitColourTerm(s.residual, s.uv, kVoxel, {}, false);
  ASSERT_TRUE(with.selected);
  const float crossing = (-0.5f * step - with.offset_rgb.x()) / with.rgb_per_m(0, 0);
  const float error_voxels = std::abs(crossing - edge_u) / static_cast<float>(kVoxel);
  std::printf("half-step crossing %.3f voxel off the edge\n", error_voxels);
  EXPECT_LT(error_voxels, 0.16f);
  EXPECT_FALSE(without.selected);
  EXPECT_EQ(without.offset_rgb, Eigen::Vector3f::Zero());
}

TEST(ColourTermDegenerate, PointsAlongALineFixTheSlopeAlongItOnly) {
  Samples s;
  for (int k = 0; k < 20; ++k) {
    const float t = (k - 9.5f) / 20.0f * static_cast<float>(kVoxel);
    s.uv.emplace_back(t, 0.0f);  // every sample on the u axis
    s.residual.push_back(Slope() * s.uv.back());
  }
  const ColourTermFit fit = FitColourTerm(s.residual, s.uv, kVoxel, {});
  ASSERT_TRUE(fit.rgb_per_m.allFinite());
  ASSERT_TRUE(fit.selected);
  EXPECT_LT((fit.rgb_per_m.col(0) - Slope().col(0)).norm(), 1e-2f);
  EXPECT_EQ(fit.rgb_per_m.col(1), Eigen::Vector3f::Zero());  // nothing says how it varies along v
}

TEST(ColourTermDegenerate, OneOrTwoSamplesOrCoincidentOnesGiveNoTerm) {
  for (int n : {0, 1, 2}) {
    const Samples s = Ramp(n, Slope(), 0.0f, 3);
    const ColourTermFit fit = FitColourTerm(s.residual, s.uv, kVoxel, {});
    EXPECT_FALSE(fit.selected) << n;
    EXPECT_TRUE(fit.rgb_per_m.allFinite()) << n;
  }
  Samples same;
  for (int k = 0; k < 10; ++k) {
    same.uv.emplace_back(0.001f, -0.002f);
    same.residual.emplace_back(0.1f * k, 0.0f, 0.0f);
  }
  const ColourTermFit fit = FitColourTerm(same.residual, same.uv, kVoxel, {});
  EXPECT_FALSE(fit.selected);
  EXPECT_TRUE(fit.rgb_per_m.allFinite());
}

TEST(ColourTermDegenerate, HighlightSamplesDoNotTiltTheTerm) {
  Samples s = Ramp(40, Slope(), 0.005f, 4);
  // Five highlight samples, all on one side of the leaf, 5 (saturated-plateau bright) above it.
  for (int k = 0; k < 5; ++k) {
    s.uv.emplace_back(0.009f, 0.002f * k - 0.004f);
    s.residual.push_back(Slope() * s.uv.back() + Eigen::Vector3f::Constant(5.0f));
  }
  const ColourTermFit fit = FitColourTerm(s.residual, s.uv, kVoxel, {});
  ASSERT_TRUE(fit.selected);
  // Rejected past 3 robust sigma: the slope is the ramp's, not pulled towards the highlight
  // (least squares would make the u slope about 250 per metre).
  EXPECT_LT((fit.rgb_per_m - Slope()).cwiseAbs().maxCoeff(), 2.0f);
}

TEST(ColourTermDegenerate, ExactFitsAndHugeValuesStayFinite) {
  const Samples exact = Ramp(10, Slope(), 0.0f, 5);
  const ColourTermFit fit = FitColourTerm(exact.residual, exact.uv, kVoxel, {});
  EXPECT_TRUE(fit.selected);
  EXPECT_TRUE(fit.rgb_per_m.allFinite());
  Samples huge = Ramp(10, 1e6f * Slope(), 0.0f, 6);
  EXPECT_TRUE(FitColourTerm(huge.residual, huge.uv, kVoxel, {}).rgb_per_m.allFinite());
}

}  // namespace
}  // namespace lumitree
