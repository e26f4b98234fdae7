#include "fit/highlight_graph.h"

#include <gtest/gtest.h>

namespace lumitree {
namespace {

// A 5 x 5 grid, spacing 1.
std::vector<Eigen::Vector2d> Grid() {
  std::vector<Eigen::Vector2d> p;
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 5; ++i) p.emplace_back(i, j);
  }
  return p;
}

TEST(NeighbourGraph, NearestPerDiagonalRegion) {
  const auto g = BuildNeighbourGraph(Grid());
  const auto& centre = g.neighbours[12];  // (2, 2)
  EXPECT_EQ(centre[0], 17);               // north (2, 3)
  EXPECT_EQ(centre[1], 13);               // east
  EXPECT_EQ(centre[2], 7);                // south
  EXPECT_EQ(centre[3], 11);               // west
  EXPECT_EQ(g.neighbours[0][2], -1);      // the corner has no south or west neighbour
  EXPECT_EQ(g.neighbours[0][3], -1);
  // Off-grid points (the thesis's fig. 2.5 elements are "a few pixels off"): still one per region.
  const auto h = BuildNeighbourGraph({{0, 0}, {0.2, 1.0}, {1.1, -0.3}, {-0.1, -0.9}, {-1.0, 0.4}});
  EXPECT_EQ(h.neighbours[0], (std::array<int, 4>{1, 2, 3, 4}));
}

TEST(FindPeaks, SinglePeakTwoPeaksAndPlateaus) {
  const auto grid = Grid();
  const auto g = BuildNeighbourGraph(grid);
  auto bump = [&](double cx, double cy) {
    std::vector<double> b;
    for (const auto& p : grid)
      b.push_back(std::exp(-((p - Eigen::Vector2d(cx, cy)).squaredNorm())));
    return b;
  };
  EXPECT_EQ(FindPeaks(g, bump(2, 2), 1e-12), std::vector<int>{12});
  // Two bumps: two peaks, two groups covering everything.
  auto b = bump(0, 0);
  const auto b2 = bump(4, 4);
  for (size_t i = 0; i < b.size(); ++i) b[i] += b2[i];
  const auto peaks = FindPeaks(g, b, 1e-12);
  EXPECT_EQ(peaks, (std::vector<int>{0, 24}));
  const auto groups = GroupByFallingGradients(g, b, peaks, 1e-12);
  EXPECT_EQ(groups[0], 0);
  EXPECT_EQ(groups[24], 1);
  EXPECT_EQ(std::count(groups.begin(), groups.end(), -1), 0);
  // A clipped plateau of 3 x 3 at the top is one peak region (all members marked).
  std::vector<double> clipped = bump(2, 2);
  for (auto& v : clipped) v = std::min(v, std::exp(-2.0));
  const auto plateau = FindPeaks(g, clipped, 1e-12);
  EXPECT_EQ(plateau.size(), 9u);
  // A shoulder (a flat step on a slope) is not a peak: a plateau member has a brighter neighbour.
  std::vector<double> slope;
  for (const auto& p : grid) slope.push_back(p.x() == 2 ? 1.0 : p.x() + 0.0 * p.y());
  slope[12] = slope[17] = slope[7] = 2.0;  // x = 2 column is a ridge of 1; make 3 members 2
  const auto ridge = FindPeaks(g, slope, 1e-12);
  for (int v : ridge)
    EXPECT_TRUE(v == 7 || v == 12 || v == 17 || v == 24 || v == 19 || v == 14 || v == 9 || v == 4)
        << v;
}

}  // namespace
}  // namespace lumitree
