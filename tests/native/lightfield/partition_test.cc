// The plan of a reconstruction in parts (lightfield/partition.h): which cells a part holds, and
// the plan file read back, or refused in one line naming the field.
#include "lightfield/partition.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "lightfield/part_samples.h"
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
  p.parts = {{0, split, 400, 550, {}, 0}, {split, 512, 600, 750, {}, 0}};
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

TEST_F(PartitionFile, ReadsAPartsSamplesFileAndAFormatTwoPlan) {
  Partition p = TwoParts(7, 100);
  p.parts[1].samples_file = "plan.json.2.samples";
  p.parts[1].samples_fnv1a64 = 0xfedcba9876543210ULL;
  Write(PartitionJson(p));
  auto q = ReadPartition(path_);
  ASSERT_TRUE(q.ok()) << q.status().message();
  EXPECT_EQ(q->parts[0].samples_file, "");
  EXPECT_EQ(q->parts[1].samples_file, "plan.json.2.samples");
  EXPECT_EQ(q->parts[1].samples_fnv1a64, 0xfedcba9876543210ULL);
  EXPECT_EQ(q->folder, path_.parent_path());
  // A plan written before parts could name their samples reads as one that names none.
  WriteWith("lumitree_partition", 2);
  ASSERT_TRUE(ReadPartition(path_).ok());
}

TEST_F(PartitionFile, RefusesASamplesFileOutsideThePlansFolderOrWithoutItsHash) {
  const std::string file = path_.string() + ": ";
  for (const char* name : {"../x.samples", "sub/x.samples", "/tmp/x.samples", "..", ""}) {
    nlohmann::json parts = nlohmann::json::parse(PartitionJson(TwoParts(7, 100)))["parts"];
    parts[0]["samples_file"] = name;
    parts[0]["samples_fnv1a64"] = "0123456789abcdef";
    WriteWith("parts", parts);
    EXPECT_EQ(Error().rfind(file + "parts[0].samples_file", 0), 0u) << name << ": " << Error();
  }
  nlohmann::json parts = nlohmann::json::parse(PartitionJson(TwoParts(7, 100)))["parts"];
  parts[1]["samples_file"] = "plan.json.2.samples";
  WriteWith("parts", parts);
  EXPECT_EQ(Error().rfind(file + "parts[1].samples_fnv1a64", 0), 0u) << Error();
  parts[1]["samples_fnv1a64"] = "0123";
  WriteWith("parts", parts);
  EXPECT_EQ(Error().rfind(file + "parts[1].samples_fnv1a64", 0), 0u) << Error();
}

// A part's samples written for two parts (one sample in both, as a halo shares it) and read
// back in order; a file cut short, damaged or of another kind is refused in one line naming it.
class PartSamples : public ::testing::Test {
 protected:
  std::filesystem::path dir_ = std::filesystem::path(::testing::TempDir()) / "lumitree_samples";
  void SetUp() override { std::filesystem::create_directories(dir_); }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static LightFieldSample Sample(int i) {
    return LightFieldSample(Eigen::Vector3f(0.1f * i, 0.2f, 0.3f),
                            Eigen::Vector3f(0.0f, 0.6f, 0.8f), uint32_t(i), 1.0f + i);
  }
  // The samples of `path`, or its error.
  static Result<std::vector<LightFieldSample>> Read(const std::filesystem::path& path,
                                                    uint64_t count, uint64_t hash) {
    std::vector<LightFieldSample> out;
    const Status s =
        ReadPartSamples(path, "parts[0].samples_file", count, hash, [&](const ViewSamples& v) {
          out.insert(out.end(), v.sample.begin(), v.sample.end());
          return Status::Ok();
        });
    if (!s.ok()) return s;
    return out;
  }
};

TEST_F(PartSamples, ReadsBackEachPartsSamplesInOrder) {
  const std::vector<std::filesystem::path> files = {dir_ / "p.1.samples", dir_ / "p.2.samples"};
  auto writer = PartSamplesWriter::Open(files);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  // More than a write block (2^16 samples), so that blocks join up on both sides.
  constexpr int kSamples = 70000;
  for (int i = 0; i < kSamples; ++i) {
    ASSERT_TRUE(writer->Append(i % 2, Sample(i)).ok());
    if (i == 5) ASSERT_TRUE(writer->Append(1 - i % 2, Sample(i)).ok());
  }
  EXPECT_FALSE(std::filesystem::exists(files[0]));  // nothing appears before the commit
  ASSERT_TRUE(writer->Commit().ok());
  ASSERT_EQ(writer->count(0), kSamples / 2 + 1u);
  auto first = Read(files[0], writer->count(0), writer->fnv1a64(0));
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_EQ(first->size(), writer->count(0));
  EXPECT_EQ(first.value()[2].view(), 4u);
  EXPECT_EQ(first.value()[3].view(), 5u);  // the shared sample, in its place
  EXPECT_EQ(first.value()[3].distance_m(), 6.0f);
  EXPECT_EQ(first->back().rgb(), Sample(kSamples - 2).rgb());
  EXPECT_EQ(first->back().dir_to_camera(), Sample(0).dir_to_camera());
  auto second = Read(files[1], writer->count(1), writer->fnv1a64(1));
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_EQ(second.value()[2].view(), 5u);
  EXPECT_EQ(second->back().view(), uint32_t(kSamples - 1));
}

TEST_F(PartSamples, RefusesAFileCutShortDamagedOrOfAnotherKind) {
  const std::filesystem::path file = dir_ / "p.1.samples";
  auto writer = PartSamplesWriter::Open({file});
  ASSERT_TRUE(writer.ok());
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(writer->Append(0, Sample(i)).ok());
  ASSERT_TRUE(writer->Commit().ok());
  const uint64_t hash = writer->fnv1a64(0);
  ASSERT_TRUE(Read(file, 100, hash).ok());
  const auto error = [&](uint64_t count, uint64_t h) {
    auto r = Read(file, count, h);
    EXPECT_FALSE(r.ok());
    const std::string m = r.ok() ? "" : r.status().message();
    EXPECT_EQ(m.rfind(file.string() + ": ", 0), 0u) << m;
    EXPECT_NE(m.find("parts[0].samples_file"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  };
  EXPECT_NE(error(99, hash).find("bytes, but its plan's 99 samples take"), std::string::npos);
  EXPECT_NE(error(100, hash ^ 1).find("do not hash"), std::string::npos);
  // One byte changed in a sample's colour: the hash finds it before any sample is handed on.
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(kPartSamplesHeaderBytes + 28 * 50 + 1);
    f.put('\x7f');
  }
  EXPECT_NE(error(100, hash).find("do not hash"), std::string::npos);
  std::ofstream(file, std::ios::binary) << "LUMIPART and something else entirely";
  EXPECT_NE(error(100, hash).find("not a lumitree part's samples"), std::string::npos);
  std::filesystem::remove(file);
  EXPECT_NE(error(100, hash).find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace lumitree
