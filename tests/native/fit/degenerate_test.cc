// Hard and degenerate leaves: every fit returns a finite, sensible model.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "appearance/sh_basis.h"
#include "fit/bounds.h"
#include "fit/intuitive_fit.h"
#include "fit/phong_fit.h"
#include "fit/sh_fit.h"
#include "synthetic_leaf.h"

namespace lumitree {
namespace {

using testing::Lobe;
using testing::Polar;
using testing::SyntheticLeaf;

LeafObservations FromColours(
    const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& dir_rgb) {
  LeafObservations leaf;
  leaf.element_size = 2.0 / 64;
  const DirectionFrame frame;
  for (const auto& [d, rgb] : dir_rgb) {
    Observation o;
    o.dir = d.normalized();
    o.disk = frame.ToDisk(o.dir);
    o.rgb = rgb;
    leaf.obs.push_back(o);
  }
  PrepareObservations(leaf, BackgroundEstimator::kMedianMad);
  return leaf;
}

void ExpectSane(const LeafObservations& leaf, const char* what) {
  for (bool bic : {false, true}) {
    PhongFitOptions o;
    o.select_by_bic = bic;
    const PhongFitResult r = FitPhongLeaf(leaf, o, nullptr);
    ASSERT_TRUE(r.background.allFinite()) << what;
    EXPECT_GE(r.background.minCoeff(), 0.0) << what;
    EXPECT_LE(r.lobes.size(), 2u) << what;
    for (const auto& l : r.lobes) {
      EXPECT_TRUE(l.rgb.allFinite() && l.centre_dir.allFinite() && std::isfinite(l.exponent))
          << what;
      EXPECT_NEAR(l.centre_dir.norm(), 1.0f, 1e-4f) << what;
      // Every test direction renders finite.
      for (const auto& o : leaf.obs) EXPECT_TRUE(l.Radiance(o.dir).allFinite()) << what;
    }
  }
  const auto h = FitIntuitiveLeaf(leaf);
  if (h) {
    EXPECT_TRUE(h->rgb.allFinite() && h->centre_disk.allFinite()) << what;
    EXPECT_GT(h->highlight_radius, h->plateau_radius) << what;
  }
  for (int degree : {2, 3}) {
    for (float c : FitShLeaf(leaf, degree)) EXPECT_TRUE(std::isfinite(c)) << what;
  }
}

TEST(DegenerateLeaves, OneSample) {
  ExpectSane(FromColours({{Eigen::Vector3d::UnitZ(), {0.5, 0.4, 0.3}}}), "one sample");
  const auto leaf = FromColours({{Eigen::Vector3d::UnitZ(), {0.5, 0.4, 0.3}}});
  const PhongFitResult r = FitPhongLeaf(leaf, {}, nullptr);
  EXPECT_TRUE(r.lobes.empty());  // one sample shows no direction dependence
  EXPECT_TRUE(r.background.isApprox(Eigen::Vector3d(0.5, 0.4, 0.3), 1e-6));
}

TEST(DegenerateLeaves, CollinearSamplesWithAHighlight) {
  // All directions on one great circle (a single ring, no elevation spread): the paraboloid fit is
  // rank-deficient across the circle.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> v;
  const PhongLobe lobe = Lobe(Polar(0.5, 0.0), {0.8, 0.8, 0.8}, 50.0);
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector3d d = Polar(0.5, k * 2 * M_PI / 60);
    v.push_back({d, Eigen::Vector3d(0.1, 0.2, 0.3) + lobe.Radiance(d).cast<double>()});
  }
  ExpectSane(FromColours(v), "collinear");
}

TEST(DegenerateLeaves, AllSamplesEqualAndDuplicateDirections) {
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> same, dup;
  for (int k = 0; k < 30; ++k) {
    same.push_back({Polar(0.1 * k, 0.7 * k), {0.3, 0.3, 0.3}});
    dup.push_back({Eigen::Vector3d::UnitX(),
                   Eigen::Vector3d::Constant(0.1 + 0.02 * k)});  // one direction, many colours
  }
  ExpectSane(FromColours(same), "all equal");
  EXPECT_TRUE(FitPhongLeaf(FromColours(same), {}, nullptr).lobes.empty());
  ExpectSane(FromColours(dup), "rank-deficient: one direction");
}

TEST(DegenerateLeaves, LobeTheColourOfTheBackgroundAndGrazingCentre) {
  SyntheticLeaf s;
  s.lobes.push_back(Lobe(Polar(0.4, 1.0), s.background, 30.0));  // same colour as the background
  ExpectSane(s.Make(), "lobe colour = background");
  const PhongFitResult r = FitPhongLeaf(s.Make(), {}, nullptr);
  ASSERT_EQ(r.lobes.size(), 1u);
  EXPECT_LT((r.lobes[0].rgb.cast<double>() - s.background).norm(),
            0.02 * s.background.norm() + 0.01);
  SyntheticLeaf grazing;
  grazing.lobes.push_back(Lobe(Polar(M_PI / 2 - 0.01, 0.0), {0.5, 0.5, 0.5}, 200.0));
  ExpectSane(grazing.Make(), "centre at grazing");
}

TEST(DegenerateLeaves, NaNFreeOnSaturatedPlateauOnly) {
  // Every observation clipped: nothing but a plateau.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> v;
  for (int k = 0; k < 20; ++k) v.push_back({Polar(0.05 * k, 0.3 * k), {1.0, 1.0, 1.0}});
  ExpectSane(FromColours(v), "all clipped");
}

// A sharp highlight that only saturated views saw: one to four clipped observations within a
// degree of each other (some with one channel below the clip), a shoulder sample or none, every
// other view on the background. Nothing bounds the lobe from above there: before the colour had
// an upper bound, 15 of these 199 leaves fitted colours above 100, up to 1.1e4 (and
// glossy_spheres captured with sensor_8bit one of 4e4), a firefly in any view near the peak.
LeafObservations ClippedPeakLeaf(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> v;
  const Eigen::Vector3d bg(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
  for (unsigned k = 0; k < 20 + seed % 60; ++k) {
    v.push_back({Eigen::Vector3d(g(rng), g(rng), std::abs(g(rng))),
                 bg + 0.003 * Eigen::Vector3d(g(rng), g(rng), g(rng))});
  }
  const Eigen::Vector3d c = Polar(0.3 + 0.8 * u(rng), 6 * u(rng));
  for (unsigned k = 0; k < 1 + seed % 4; ++k) {
    const Eigen::Vector3d rgb(1.0, seed % 3 ? 1.0 : 0.8 + 0.2 * u(rng),
                              seed % 5 ? 1.0 : 0.6 + 0.4 * u(rng));
    v.push_back({c + 0.01 * Eigen::Vector3d(g(rng), g(rng), g(rng)), rgb});
  }
  for (unsigned k = 0; k < seed % 3; ++k) {
    v.push_back({c + 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng)),
                 bg + Eigen::Vector3d::Constant(0.3 * u(rng))});
  }
  LeafObservations leaf = FromColours(v);
  PrepareObservations(leaf, BackgroundEstimator::kMedianMad, /*clip_level=*/1.0);
  return leaf;
}

TEST(DegenerateLeaves, AClippedPeakWithNoFalloffKeepsABoundedColour) {
  for (unsigned seed = 1; seed < 200; ++seed) {
    const LeafObservations leaf = ClippedPeakLeaf(seed);
    for (bool bic : {false, true}) {
      PhongFitOptions o;
      o.select_by_bic = bic;
      for (const auto& l : FitPhongLeaf(leaf, o, nullptr).lobes) {
        EXPECT_LE(l.rgb.maxCoeff(), kMaxSpecularRgb) << "seed " << seed << " n " << l.exponent;
        EXPECT_TRUE(l.rgb.allFinite() && std::isfinite(l.exponent)) << "seed " << seed;
      }
    }
  }
}

// Diffuse leaves with noise get no lobe in at least 99% of cases (auto).
TEST(AutoCriterion, DiffuseNoisyLeavesGetNoLobe) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.05, 0.8);
  int with_lobes = 0, skipped = 0;
  const int leaves = 1000;
  FitCounters counters;
  PhongFitOptions o;
  o.select_by_bic = true;
  for (int l = 0; l < leaves; ++l) {
    SyntheticLeaf s;
    s.background = Eigen::Vector3d(u(rng), u(rng), u(rng));
    s.noise_sigma = 0.01 * s.background.mean();  // 1% noise, the 64-spp Cycles level
    s.sparse = 50;
    s.seed = 1000 + l;
    const PhongFitResult r = FitPhongLeaf(s.Make(), o, &counters);
    with_lobes += !r.lobes.empty();
  }
  skipped = static_cast<int>(counters.skipped_flat.load());
  std::printf("diffuse leaves with a lobe: %d / %d (fitted at all: %d)\n", with_lobes, leaves,
              leaves - skipped);
  EXPECT_LE(with_lobes, leaves / 100);
  // Most of them never reach Ceres: the cheap skip.
  EXPECT_GT(skipped, leaves * 9 / 10);
}

TEST(AutoCriterion, KeepsARealLobeAndDropsANoiseBump) {
  PhongFitOptions o;
  o.select_by_bic = true;
  SyntheticLeaf real;
  real.lobes.push_back(Lobe(Polar(0.3, 0.0), {0.3, 0.3, 0.3}, 40.0));
  real.noise_sigma = 0.003;
  EXPECT_EQ(FitPhongLeaf(real.Make(), o, nullptr).lobes.size(), 1u);
  // A single bright outlier (a firefly) is a peak, but one observation cannot support a lobe's 7
  // parameters (BIC would keep it: it removes the largest residual), so it gets none.
  SyntheticLeaf flat;
  flat.noise_sigma = 0.003;
  LeafObservations leaf = flat.Make();
  leaf.obs[5].rgb += Eigen::Vector3d::Constant(0.2);
  PrepareObservations(leaf, BackgroundEstimator::kMedianMad);
  FitCounters c;
  const auto r = FitPhongLeaf(leaf, o, &c);
  EXPECT_TRUE(r.lobes.empty());
}

TEST(Intuitive, RecoversCentreAndPlateauOfAClippedHighlight) {
  SyntheticLeaf s;
  s.lobes.push_back(Lobe(Polar(0.3, 0.5), {0.8, 0.8, 0.8}, 100.0));
  s.clip = s.background.maxCoeff() + 0.5;
  const LeafObservations leaf = s.Make();
  const auto h = FitIntuitiveLeaf(leaf);
  ASSERT_TRUE(h.has_value());
  const Eigen::Vector2d truth = DirectionFrame().ToDisk(Polar(0.3, 0.5));
  // The plateau is symmetric about the true centre; its mean lands within an element.
  EXPECT_LT((h->centre_disk.cast<double>() - truth).norm(), 0.01);
  EXPECT_GT(h->plateau_radius, 0.0f);
  EXPECT_GT(h->highlight_radius, h->plateau_radius);
  EXPECT_FALSE(FitIntuitiveLeaf(SyntheticLeaf().Make()).has_value());  // no highlight at all
}

TEST(Sh, FitsALowOrderFunctionExactly) {
  // colour(d) = 0.5 + 0.2 z is in the span of degree 1: the degree-2 fit reproduces it.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> v;
  std::mt19937 rng(2);
  std::normal_distribution<double> g;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    v.push_back({d, Eigen::Vector3d::Constant(0.5 + 0.2 * d.z())});
  }
  const auto leaf = FromColours(v);
  const auto c = FitShLeaf(leaf, 2);
  double basis[9];
  for (const auto& o : leaf.obs) {
    ShBasis(2, o.dir, basis);
    double value = 0;
    for (int k = 0; k < 9; ++k) value += c[3 * k] * basis[k];
    // The ridge (1e-2 of the mean diagonal) shrinks the z term slightly: measured error < 0.006.
    EXPECT_NEAR(value, o.rgb.x(), 0.01);
  }
}

}  // namespace
}  // namespace lumitree
