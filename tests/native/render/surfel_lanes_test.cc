#include "render/surfel_lanes.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace lumitree {
namespace {

// 64 random surfels in front of a 32 x 32 px camera turned off the axes: sizes from a fifth of a
// pixel to a few pixels, every orientation (some edge-on, some facing away), a few behind the
// camera or across its near plane.
SurfelColumns RandomColumns(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-1.0f, 1.0f), size(0.005f, 0.2f);
  std::normal_distribution<float> dir(0.0f, 1.0f);
  SurfelColumns s;
  for (auto& c : s.column) c.resize(BlockInCamera::kLanes);
  using C = SurfelColumns;
  for (size_t l = 0; l < BlockInCamera::kLanes; ++l) {
    const Eigen::Vector3f p(pos(rng), pos(rng), -2.5f * pos(rng) - 1.0f);
    Eigen::Vector3f n(dir(rng), dir(rng), dir(rng));
    n.normalize();
    const Eigen::Vector3f u = n.unitOrthogonal(), v = n.cross(u);
    const float a = size(rng), b = size(rng);
    const float e[4] = {-a, a, -b, b};
    for (int i = 0; i < 3; ++i) {
      s.column[C::kPx + i][l] = p(i);
      s.column[C::kNx + i][l] = n(i);
      s.column[C::kUx + i][l] = u(i);
      s.column[C::kVx + i][l] = v(i);
    }
    for (int i = 0; i < 4; ++i) s.column[C::kU0 + i][l] = e[i];
    s.column[C::kRadius][l] = std::sqrt(a * a + b * b);
  }
  return s;
}

PinholeCamera TurnedCamera() {
  PinholeCamera c;
  c.width_px = c.height_px = 32;
  c.fl_x_px = c.fl_y_px = 30.0;
  c.cx_px = c.cy_px = 16.0;
  c.world_from_cam = Eigen::Isometry3d(
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()).toRotationMatrix());
  c.world_from_cam.translation() = Eigen::Vector3d(0.1, -0.05, 0.2);
  return c;
}

// Every build the machine runs gives the baseline's bits, lane for lane, for full and partial
// blocks (the renderer relies on this to render the same pixels on every machine).
TEST(SurfelLanes, EveryInstructionSetGivesTheBaselinesBits) {
  const CameraFrame cf(TurnedCamera());
  int compared = 0;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    const SurfelColumns s = RandomColumns(seed);
    for (size_t count : {BlockInCamera::kLanes, size_t{37}, size_t{1}}) {
      BlockInCamera baseline;
      std::memset(&baseline, 0, sizeof baseline);
      ProjectBlockWith(LaneInstructions::kBaseline, s, cf, 0, count, &baseline);
      for (LaneInstructions isa : {LaneInstructions::kAvx2, LaneInstructions::kX8664V4}) {
        if (!MachineRuns(isa)) continue;
        BlockInCamera other;
        std::memset(&other, 0, sizeof other);
        ProjectBlockWith(isa, s, cf, 0, count, &other);
        EXPECT_EQ(std::memcmp(&baseline, &other, sizeof baseline), 0)
            << "seed " << seed << ", " << count << " lanes, instruction set "
            << static_cast<int>(isa);
        ++compared;
      }
    }
  }
  // This machine (x86-64 with AVX2 at least) compares something; a baseline-only machine would
  // compare nothing, which is no failure of the builds.
  if (!MachineRuns(LaneInstructions::kAvx2)) GTEST_SKIP() << "only the baseline runs here";
  EXPECT_GT(compared, 0);
}

// The random blocks exercise both paths and every outcome: window hits, boxes too large for the
// window, and empty boxes; otherwise the comparison above would compare little.
TEST(SurfelLanes, TheRandomBlocksHitWindowsAndLargeBoxesAlike) {
  const CameraFrame cf(TurnedCamera());
  int hits = 0, large = 0, empty = 0;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    BlockInCamera b;
    ProjectBlockWith(LaneInstructions::kBaseline, RandomColumns(seed), cf, 0, BlockInCamera::kLanes,
                     &b);
    for (size_t k = 0; k < BlockInCamera::kLanes; ++k) {
      const bool box = b.col0[k] <= b.col1[k] && b.row0[k] <= b.row1[k];
      empty += !box;
      large += box && !b.window_fits[k];
      hits += b.window_hits[k] != 0;
    }
  }
  EXPECT_GT(hits, 20);
  EXPECT_GT(large, 20);
  EXPECT_GT(empty, 20);
}

}  // namespace
}  // namespace lumitree
