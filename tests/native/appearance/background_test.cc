#include "appearance/background.h"

#include <gtest/gtest.h>

#include <random>

namespace lumitree {
namespace {

TEST(Background, SingleSampleAndEqualSamplesAreThemselves) {
  const std::vector<Eigen::Vector3f> one = {{0.2f, 0.4f, 0.6f}};
  EXPECT_TRUE(BackgroundSeedStdDev(one).isApprox(one[0]));
  EXPECT_TRUE(BackgroundMedianMad(one).isApprox(one[0]));
  const std::vector<Eigen::Vector3f> same(9, Eigen::Vector3f(0.1f, 0.1f, 0.9f));
  EXPECT_TRUE(BackgroundSeedStdDev(same).isApprox(same[0]));
  EXPECT_TRUE(BackgroundMedianMad(same).isApprox(same[0]));
  EXPECT_EQ(BackgroundMedianMad({}), Eigen::Vector3f::Zero());
}

TEST(Background, SeedMethodWithSlipsFixedHandComputed) {
  // Values 1, 1, 1, 1, 5: mean 1.8 (divided by n), sample std sqrt(12.8 / 4) = 1.789; the four 1s
  // are inliers (|1.8 - 1| <= 1.789), the 5 is not: background 1. The thesis's literal (3.4) would
  // keep only the 5 and divide by n - 1: 1.25.
  std::vector<Eigen::Vector3f> v(4, Eigen::Vector3f::Ones());
  v.push_back(Eigen::Vector3f::Constant(5.0f));
  EXPECT_NEAR(BackgroundSeedStdDev(v).x(), 1.0f, 1e-6f);
}

// Synthetic leaves like the thesis's (3.2.1, fig. 3.3): a true background with noise, anti-aliasing
// outliers mixed towards a black background, and a highlight on a share of the directions.
struct Trial {
  double seed_error = 0.0;
  double robust_error = 0.0;
};

Trial RunSyntheticLeaves(double aa_share, double highlight_share, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  Trial t;
  const int leaves = 500, n = 48;
  for (int l = 0; l < leaves; ++l) {
    const Eigen::Vector3f truth(0.2f + 0.6f * u(rng), 0.2f + 0.6f * u(rng), 0.2f + 0.6f * u(rng));
    std::vector<Eigen::Vector3f> c;
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3f x = truth + Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
      const float r = u(rng);
      if (r < aa_share) {
        x *= u(rng);  // pixel partly covering the black background
      } else if (r < aa_share + highlight_share) {
        x += Eigen::Vector3f::Constant(0.5f + u(rng));  // a highlight adds white light
      }
      c.push_back(x);
    }
    t.seed_error += (BackgroundSeedStdDev(c) - truth).norm() / leaves;
    t.robust_error += (BackgroundMedianMad(c) - truth).norm() / leaves;
  }
  return t;
}

TEST(Background, RobustEstimatorWinsOnAntiAliasingOutliersAndHighlights) {
  // Mean colour error over 500 leaves x 48 samples, noise sigma 0.01, measured:
  //   10% AA outliers:          the thesis, §0.0043, median/MAD 0.0025  (the thesis's fence removes
  //   most) 10% AA + 20% highlight:   the thesis, §0.039,  median/MAD 0.0038  (the highlight drags
  //   the mean) no outliers:              the thesis, §0.0026, median/MAD 0.0023
  // So the robust estimator wins, by 10x once a highlight covers a fifth of the directions, which
  // is why it is the default. Bounds below leave ~35% margin over those numbers.
  const Trial aa = RunSyntheticLeaves(0.10, 0.0, 1);
  const Trial both = RunSyntheticLeaves(0.10, 0.20, 2);
  const Trial clean = RunSyntheticLeaves(0.0, 0.0, 3);
  EXPECT_LT(aa.robust_error, 0.8 * aa.seed_error);
  EXPECT_LT(both.robust_error, 0.15 * both.seed_error);
  EXPECT_LT(aa.robust_error, 0.0035);
  EXPECT_LT(both.robust_error, 0.0052);
  EXPECT_NEAR(clean.robust_error, clean.seed_error, 0.001);
  RecordProperty("seed_error_aa", std::to_string(aa.seed_error));
  RecordProperty("robust_error_aa", std::to_string(aa.robust_error));
  std::printf(
      "background error, 10%% AA: seed %.4f robust %.4f; +20%% highlight: seed %.4f "
      "robust %.4f; clean: seed %.4f robust %.4f\n",
      aa.seed_error, aa.robust_error, both.seed_error, both.robust_error, clean.seed_error,
      clean.robust_error);
}

}  // namespace
}  // namespace lumitree
