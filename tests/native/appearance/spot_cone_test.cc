#include "appearance/spot_cone.h"

#include <gtest/gtest.h>

#include <cmath>

namespace lumitree {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Blender's default spot: a 45-degree cone (half-angle 22.5) with blend 0.15.
const double kCosHalf = std::cos(22.5 * kDeg);

TEST(SpotConeShare, OnTheAxisFullOutsideNothingInsideTheCosine) {
  EXPECT_DOUBLE_EQ(SpotConeShare(1.0, kCosHalf, 0.15), 1.0);
  EXPECT_EQ(SpotConeShare(std::cos(23.0 * kDeg), kCosHalf, 0.15), 0.0);
  EXPECT_EQ(SpotConeShare(kCosHalf, kCosHalf, 0.15), 0.0);  // on the edge itself
  EXPECT_EQ(SpotConeShare(-1.0, kCosHalf, 0.15), 0.0);      // behind the spot
  // Inside the rim the share is the cosine off the axis, as Cycles shades it.
  const double c = std::cos(10.0 * kDeg);
  EXPECT_DOUBLE_EQ(SpotConeShare(c, kCosHalf, 0.15), c);
}

// The rim: smoothstep over the inner (1 - cos_half) blend of the cosine, continuous (with its
// slope) at both ends, rising monotonically; blend 0 is a hard edge.
TEST(SpotConeShare, TheRimEasesSmoothlyAndBlendZeroIsAHardEdge) {
  const double rim = (1.0 - kCosHalf) * 0.15;
  // Halfway across the rim smoothstep is 1/2.
  const double mid = kCosHalf + 0.5 * rim;
  EXPECT_NEAR(SpotConeShare(mid, kCosHalf, 0.15), 0.5 * mid, 1e-14);
  const double eps = 1e-9 * rim;
  EXPECT_NEAR(SpotConeShare(kCosHalf + eps, kCosHalf, 0.15), 0.0, 1e-12);
  const double inner = kCosHalf + rim - eps;
  EXPECT_NEAR(SpotConeShare(inner, kCosHalf, 0.15), inner, 1e-12);
  double last = 0.0;
  for (int i = 1; i <= 100; ++i) {
    const double share = SpotConeShare(kCosHalf + rim * i / 100.0, kCosHalf, 0.15);
    EXPECT_GT(share, last) << i;
    last = share;
  }
  EXPECT_DOUBLE_EQ(SpotConeShare(kCosHalf + 1e-12, kCosHalf, 0.0), kCosHalf + 1e-12);
  // A whole-cone blend eases from the edge all the way to the axis.
  EXPECT_LT(SpotConeShare(std::cos(5.0 * kDeg), kCosHalf, 1.0), std::cos(5.0 * kDeg));
  EXPECT_DOUBLE_EQ(SpotConeShare(1.0, kCosHalf, 1.0), 1.0);
}

// A half-space spot (Blender's 180 degrees) is a flat emitter's cosine: 0 at 90 degrees.
TEST(SpotConeShare, AHalfSpaceSpotIsAFlatEmittersCosine) {
  for (double deg : {0.0, 30.0, 60.0, 89.0})
    EXPECT_DOUBLE_EQ(SpotConeShare(std::cos(deg * kDeg), 0.0, 0.0), std::cos(deg * kDeg)) << deg;
  EXPECT_EQ(SpotConeShare(std::cos(91.0 * kDeg), 0.0, 0.0), 0.0);
}

}  // namespace
}  // namespace lumitree
