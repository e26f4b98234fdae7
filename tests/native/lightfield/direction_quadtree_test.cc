#include "lightfield/direction_quadtree.h"

#include <gtest/gtest.h>

namespace lumitree {
namespace {

LightFieldSample Sample(const Eigen::Vector3d& dir, float value) {
  return {Eigen::Vector3f::Constant(value), dir.normalized().cast<float>(), 0};
}

TEST(DirectionQuadtree, AveragesSamplesOfOneElementAndSortsInZOrder) {
  const DirectionFrame frame;
  std::vector<LightFieldSample> s = {Sample({0.0, 0.0, 1.0}, 1.0f),
                                     Sample({1e-4, 0.0, 1.0}, 3.0f),   // same element (centre)
                                     Sample({1.0, 0.0, 0.0}, 5.0f),    // horizon, azimuth 0
                                     Sample({-1.0, 0.0, 0.0}, 7.0f)};  // horizon, azimuth pi
  const auto q = DirectionQuadtree::Build(s, frame, 8);
  ASSERT_EQ(q.elements().size(), 3u);
  size_t total = 0;
  for (const auto& e : q.elements()) total += e.count;
  EXPECT_EQ(total, 4u);
  // The pole sits on the corner of the four central elements and goes to the upper one (4, 4).
  const QuadtreeElement* centre = q.Nearest(Eigen::Vector2d(0.01, 0.01));
  ASSERT_NE(centre, nullptr);
  EXPECT_EQ(centre->count, 2u);
  EXPECT_FLOAT_EQ(centre->rgb.x(), 2.0f);
  // 90 deg maps to radius 0.5: x = (0.5 + 1) / 2 * 8 = 6 for azimuth 0, 2 for azimuth pi.
  EXPECT_FLOAT_EQ(q.Nearest(Eigen::Vector2d(0.55, 0.0))->rgb.x(), 5.0f);
  EXPECT_FLOAT_EQ(q.Nearest(Eigen::Vector2d(-0.55, 0.0))->rgb.x(), 7.0f);
}

TEST(DirectionQuadtree, ElementsClampOntoTheGrid) {
  EXPECT_EQ(DirectionQuadtree::ElementOf({1.0, -1.0}, 16), Eigen::Vector2i(15, 0));
  EXPECT_EQ(DirectionQuadtree::ElementOf({-1.0, 0.999}, 16), Eigen::Vector2i(0, 15));
  const Eigen::Vector2d c = DirectionQuadtree::ElementCentre(15, 0, 16);
  EXPECT_EQ(DirectionQuadtree::ElementOf(c, 16), Eigen::Vector2i(15, 0));
}

TEST(DirectionQuadtree, EmptyHasNoNearest) {
  const auto q = DirectionQuadtree::Build({}, DirectionFrame(), 4);
  EXPECT_EQ(q.Nearest({0, 0}), nullptr);
}

}  // namespace
}  // namespace lumitree
