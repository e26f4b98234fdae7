#include "fit/phong_fit.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "synthetic_leaf.h"

namespace lumitree {
namespace {

using testing::HalfWidthRad;
using testing::Lobe;
using testing::Polar;
using testing::SyntheticLeaf;

double AngleRad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

bool AllFinite(const PhongFitResult& r) {
  if (!r.background.allFinite()) return false;
  for (const auto& l : r.lobes) {
    if (!l.rgb.allFinite() || !l.centre_dir.allFinite() || !std::isfinite(l.exponent)) return false;
  }
  return true;
}

struct Errors {
  double angle_hw = 0;  // centre error in half-widths
  double log_n = 0;
  double colour_rel = 0;
};

// Matches each true lobe to the nearest fitted one.
Errors Compare(const std::vector<PhongLobe>& truth, const PhongFitResult& fit) {
  Errors e;
  for (const auto& t : truth) {
    double best = 1e9;
    const PhongLobe* m = nullptr;
    for (const auto& f : fit.lobes) {
      const double a = AngleRad(t.centre_dir.cast<double>(), f.centre_dir.cast<double>());
      if (a < best) best = a, m = &f;
    }
    if (!m) return {1e9, 1e9, 1e9};
    e.angle_hw = std::max(e.angle_hw, best / HalfWidthRad(t.exponent));
    e.log_n = std::max(e.log_n, std::abs(std::log(double(m->exponent) / t.exponent)));
    e.colour_rel = std::max(e.colour_rel, double((m->rgb - t.rgb).norm() / t.rgb.norm()));
  }
  return e;
}

// The grid of hard cases (native/README.md, "Numerics"): exponents 1..1e4 (log-spaced), the centre
// on the axis, near 90 deg and outside the observed directions, one lobe and two, two colours, with
// and without noise, with and without clipping. Per category, the worst error over the cases whose
// lobe count is right, and how often the count is right. Bounds are the measured values (printed)
// with some margin.
struct Category {
  const char* name;
  Errors worst = {};
  int total = 0, count_right = 0;
};

std::array<Category, 5> RunGrid(bool bic) {
  PhongFitOptions options;
  options.select_by_bic = bic;
  FitCounters counters;
  int cases = 0;
  std::array<Category, 5> cats = {
      Category{"clean"}, Category{"noise 0.005"}, Category{"clipped at 70% of the peak"},
      Category{"centre outside the samples"}, Category{"two lobes (all kinds)"}};
  for (double n : {1.0, 10.0, 100.0, 1000.0, 10000.0}) {
    for (int where = 0; where < 3; ++where) {  // on the axis, near 90 deg, centre outside samples
      for (int lobes = 1; lobes <= 2; ++lobes) {
        for (int colour = 0; colour < 2; ++colour) {
          for (int noisy = 0; noisy < 2; ++noisy) {
            for (int clipped = 0; clipped < 2; ++clipped) {
              if (n == 1.0 && lobes == 2) continue;  // two cos^1 lobes are one broad lobe
              SyntheticLeaf s;
              const Eigen::Vector3d rgb =
                  colour ? Eigen::Vector3d(0.9, 0.3, 0.2) : Eigen::Vector3d(0.6, 0.6, 0.6);
              const double polar = where == 1 ? 1.4 : 0.0;  // 80 deg
              s.lobes.push_back(Lobe(Polar(polar, 0.3), rgb, n));
              if (lobes == 2) s.lobes.push_back(Lobe(Polar(polar + 0.9, 2.5), 0.5 * rgb, n));
              s.patch_offset = where == 2 ? 3.0 : 0.0;
              s.noise_sigma = noisy ? 0.005 : 0.0;
              // Clip at 70% of the peak: the top of the lobe becomes a plateau.
              s.clip = clipped ? s.background.maxCoeff() + 0.7 * rgb.maxCoeff() : 0.0;
              s.seed = ++cases;
              const LeafObservations leaf = s.Make();
              const PhongFitResult r = FitPhongLeaf(leaf, options, &counters);
              EXPECT_TRUE(AllFinite(r)) << cases;
              for (const auto& l : r.lobes) {
                EXPECT_GE(l.exponent, 1.0f);
                EXPECT_LE(l.exponent, 2e4f);
              }
              Category& c = lobes == 2   ? cats[4]
                            : where == 2 ? cats[3]
                            : clipped    ? cats[2]
                            : noisy      ? cats[1]
                                         : cats[0];
              ++c.total;
              const Errors e = Compare(s.lobes, r);
              if (r.lobes.size() != s.lobes.size()) {  // a diagnostic line
                std::printf(
                    "  miss: n %g where %d lobes %d colour %d noisy %d clipped %d: found %zu\n", n,
                    where, lobes, colour, noisy, clipped, r.lobes.size());
                continue;
              }
              ++c.count_right;
              c.worst.angle_hw = std::max(c.worst.angle_hw, e.angle_hw);
              c.worst.log_n = std::max(c.worst.log_n, e.log_n);
              c.worst.colour_rel = std::max(c.worst.colour_rel, e.colour_rel);
            }
          }
        }
      }
    }
  }
  std::printf("%s: %llu solves, %llu bounded, %llu fallbacks\n", bic ? "auto" : "phong",
              (unsigned long long)counters.solves.load(),
              (unsigned long long)counters.bounded_solves.load(),
              (unsigned long long)counters.fallbacks.load());
  for (const Category& c : cats) {
    std::printf(
        "  %-28s lobe count right %d/%d; worst centre %.3f half-widths, |log n| %.3f, colour "
        "%.3f\n",
        c.name, c.count_right, c.total, c.worst.angle_hw, c.worst.log_n, c.worst.colour_rel);
  }
  return cats;
}

// Accuracy bounds shared by both methods (cases whose count is right). Measured worst values,
// over both: one lobe observed: centre 0.007 half-widths, |log n| 0.013, colour 0.037 (clipped);
// centre outside the samples (1.2..4.8 half-widths off): 0.089, 0.045, 0.121; two lobes: 0.204,
// 0.067, 0.230 (the dimmer lobe, noise and clipping).
void ExpectAccuracy(const std::array<Category, 5>& cats) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(cats[k].worst.angle_hw, 0.011) << cats[k].name;
    EXPECT_LT(cats[k].worst.log_n, 0.02) << cats[k].name;
    EXPECT_LT(cats[k].worst.colour_rel, 0.055) << cats[k].name;
  }
  EXPECT_LT(cats[3].worst.angle_hw, 0.14);
  EXPECT_LT(cats[3].worst.log_n, 0.07);
  EXPECT_LT(cats[3].worst.colour_rel, 0.18);
  EXPECT_LT(cats[4].worst.angle_hw, 0.31);
  EXPECT_LT(cats[4].worst.log_n, 0.1);
  EXPECT_LT(cats[4].worst.colour_rel, 0.35);
}

int OneLobeRight(const std::array<Category, 5>& cats) {
  return cats[0].count_right + cats[1].count_right + cats[2].count_right + cats[3].count_right;
}

TEST(PhongFit, AutoRecoversKnownLobesOverTheGrid) {
  const auto cats = RunGrid(true);
  ExpectAccuracy(cats);
  // Measured: one lobe right in 120 of 120 (an earlier build of the solver missed one:
  // n = 1, noisy and clipped, a noise bump on the hemisphere-wide lobe); two lobes right in 94 of
  // 96 (the misses: broad n = 10 pairs 2.4 half-widths apart, centres outside the samples).
  EXPECT_GE(OneLobeRight(cats), 118);
  EXPECT_GE(cats[4].count_right, 92);
}

TEST(PhongFit, PhongRecoversKnownLobesOverTheGrid) {
  const auto cats = RunGrid(false);
  ExpectAccuracy(cats);
  // Measured: one lobe right in 115 of 120 (the misses: four at n = 1 and one at n = 10, all with
  // noise: a second lobe on a noise bump of a broad lobe, which phong, unlike auto, does not weigh
  // against its parameters); two lobes 94/96.
  EXPECT_GE(OneLobeRight(cats), 113);
  EXPECT_GE(cats[4].count_right, 92);
}

}  // namespace
}  // namespace lumitree
