// The plan of a reconstruction in parts (lightfield/partition.h): which cells a part holds, and
// the plan file read back, or refused in one line naming the field.
#include "lightfield/partition.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "util/checksum.h"

namespace lumitree {
namespace {

// Two parts over coarse_levels 3 (8 cells a side): cells [0, split) and [split, 512).
Partition TwoParts(int halo_leaves, uint64_t split) {
  Partition p;
  p.transforms_hash = 0x0123456789abcdefULL;
  p.voxel_scale = 1.0;
  p.bounds_m =
      Eigen::AlignedBox3d(Eigen::Vector3d(-1.0, -1.0, 0.0), Eigen::Vector3d(1.0, 1.0, 0.5));
  p.voxel_m = 0.05;
  p.samples = 1000;
  p.samples_above_one = 3;
  p.coarse_levels = 3;
  p.halo_leaves = halo_leaves;
  p.parts = {{0, split, 400, 550}, {split, 512, 600, 750}};
  return p;
}

// Held: within `reach` coarse cells (Chebyshev) of some cell of the part, by brute force.
std::vector<bool> HeldByBruteForce(const Partition& p, size_t part, int reach) {
  std::vector<bool> held(512, false);
  for (uint64_t c = 0; c < 512; ++c) {
    const Eigen::Vector3i a = MortonDecode(c);
    for (uint64_t o = p.parts[part].first_cell; o < p.parts[part].end_cell && !held[c]; ++o)
      held[c] = (MortonDecode(o) - a).cwiseAbs().maxCoeff() <= reach;
  }
  return held;
}

TEST(Partition, APartHoldsTheCellsWithinItsHaloAndNoOthers) {
  // Grid levels 3 (one leaf a coarse cell) and 5 (4 leaves a coarse cell): a halo of h leaves
  // reaches ceil(h / leaves per cell) cells.
  struct Case {
    int grid_levels, halo_leaves, reach_cells;
  } cases[] = {{3, 0, 0}, {3, 2, 2}, {3, 7, 7}, {5, 1, 1}, {5, 4, 1}, {5, 7, 2}};
  for (const Case& c : cases) {
    for (uint64_t split : {1u, 100u, 300u}) {
      const Partition p = TwoParts(c.halo_leaves, split);
      const OctreeGrid grid(Eigen::Vector3d::Zero(), 0.1, c.grid_levels);
      for (size_t part = 0; part < 2; ++part) {
        EXPECT_EQ(p.CellsHeld(part, grid), HeldByBruteForce(p, part, c.reach_cells))
            << "grid levels " << c.grid_levels << ", halo " << c.halo_leaves << ", split " << split
            << ", part " << part;
      }
    }
  }
}

TEST(Partition, TheHaloCoversWhatTheNeighbourhoodStepsRead) {
  // The surfels' growth probes 4 voxels out and half a voxel aside, then needs the
  // neighbourhood normals (2 cells) of what it finds.
  LightFieldOptions options;
  EXPECT_EQ(HaloLeaves(options), 7);
  options.surface.max_reach_voxels = 1.0;
  EXPECT_EQ(HaloLeaves(options), 4);
}

class PartitionFile : public ::testing::Test {
 protected:
  std::filesystem::path path_ =
      std::filesystem::path(::testing::TempDir()) / "lumitree_partition_test.json";
  void TearDown() override { std::filesystem::remove(path_); }

  void Write(const std::string& text) { std::ofstream(path_, std::ios::binary) << text; }
  // The plan's JSON with one field replaced (or removed, for a null value).
  void WriteWith(const std::string& key, const nlohmann::json& value) {
    nlohmann::json doc = nlohmann::json::parse(PartitionJson(TwoParts(7, 100)));
    if (value.is_null()) {
      doc.erase(key);
    } else {
      doc[key] = value;
    }
    Write(doc.dump());
  }
  std::string Error() {
    auto p = ReadPartition(path_);
    EXPECT_FALSE(p.ok());
    if (p.ok()) return "";
    EXPECT_EQ(p.status().message().find('\n'), std::string::npos);  // one line
    return p.status().message();
  }
};

TEST_F(PartitionFile, ReadsBackWhatItWrote) {
  const Partition p = TwoParts(7, 100);
  const std::string text = PartitionJson(p);
  Write(text);
  auto q = ReadPartition(path_);
  ASSERT_TRUE(q.ok()) << q.status().message();
  EXPECT_EQ(q->transforms_hash, p.transforms_hash);
  EXPECT_EQ(q->bounds_m.min(), p.bounds_m.min());
  EXPECT_EQ(q->bounds_m.max(), p.bounds_m.max());
  EXPECT_EQ(q->voxel_m, p.voxel_m);  // exactly: every part must find the same grid
  EXPECT_EQ(q->samples, p.samples);
  EXPECT_EQ(q->samples_above_one, p.samples_above_one);
  EXPECT_EQ(q->coarse_levels, p.coarse_levels);
  EXPECT_EQ(q->halo_leaves, p.halo_leaves);
  ASSERT_EQ(q->parts.size(), 2u);
  EXPECT_EQ(q->parts[1].first_cell, 100u);
  EXPECT_EQ(q->parts[1].samples, 600u);
  EXPECT_EQ(q->parts[1].held_samples, 750u);
  EXPECT_EQ(q->file_hash, Fnv1a64(text));
}

TEST_F(PartitionFile, RefusesABadFieldInOneLineNamingIt) {
  const std::string file = path_.string() + ": ";
  WriteWith("lumitree_partition", 1);  // a plan from before parts gave their held samples
  EXPECT_EQ(Error().rfind(file + "lumitree_partition", 0), 0u) << Error();
  WriteWith("transforms_fnv1a64", "xyz");
  EXPECT_EQ(Error().rfind(file + "transforms_fnv1a64", 0), 0u) << Error();
  WriteWith("voxel_m", 0.0);
  EXPECT_EQ(Error().rfind(file + "voxel_m", 0), 0u) << Error();
  WriteWith("bounds_min_m", nlohmann::json::array({0.0, 0.0}));
  EXPECT_EQ(Error().rfind(file + "bounds_min_m", 0), 0u) << Error();
  WriteWith("bounds_max_m", nlohmann::json::array({-2.0, 1.0, 1.0}));
  EXPECT_EQ(Error().rfind(file + "bounds_max_m", 0), 0u) << Error();
  WriteWith("samples", nullptr);
  EXPECT_EQ(Error().rfind(file + "samples", 0), 0u) << Error();
  WriteWith("coarse_levels", 9);
  EXPECT_EQ(Error().rfind(file + "coarse_levels", 0), 0u) << Error();
  // Parts that leave a gap, overlap, stop short or do not add up to the samples.
  const auto parts = [](uint64_t a, uint64_t b, uint64_t c, uint64_t samples_b,
                        uint64_t held_a = 550) {
    return nlohmann::json::array(
        {{{"first_cell", 0}, {"end_cell", a}, {"samples", 400}, {"held_samples", held_a}},
         {{"first_cell", b}, {"end_cell", c}, {"samples", samples_b}, {"held_samples", 1000}}});
  };
  WriteWith("parts", parts(100, 101, 512, 600));
  EXPECT_EQ(Error().rfind(file + "parts[1]", 0), 0u) << Error();
  WriteWith("parts", parts(100, 99, 512, 600));
  EXPECT_EQ(Error().rfind(file + "parts[1]", 0), 0u) << Error();
  WriteWith("parts", parts(100, 100, 511, 600));
  EXPECT_EQ(Error().rfind(file + "parts", 0), 0u) << Error();
  WriteWith("parts", parts(100, 100, 512, 601));
  EXPECT_EQ(Error().rfind(file + "parts", 0), 0u) << Error();
  // A part holds at least its own samples, and at most all of them.
  WriteWith("parts", parts(100, 100, 512, 600, 399));
  EXPECT_EQ(Error().rfind(file + "parts[0].held_samples", 0), 0u) << Error();
  WriteWith("parts", parts(100, 100, 512, 600, 1001));
  EXPECT_EQ(Error().rfind(file + "parts[0].held_samples", 0), 0u) << Error();
  WriteWith("parts", nlohmann::json::array());
  EXPECT_EQ(Error().rfind(file + "parts", 0), 0u) << Error();
  Write("{\"lumitree_partition\": ");
  EXPECT_EQ(Error().rfind(file + "not valid JSON", 0), 0u) << Error();
}

}  // namespace
}  // namespace lumitree
