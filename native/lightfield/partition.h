// A reconstruction split into parts that separate processes, or machines, build and fit on their
// own (native/README.md, "Parts"). The plan fixes what every part must share: the voxel and the
// grid, which come from all of the samples, and the count the 8-bit sensor check makes over all
// of them. Each part is a run of consecutive coarse cells in Morton order, so that its leaves are
// a run of the whole light field's; a part holds the samples of its own cells and of the cells
// within its halo, enough for every neighbourhood step of its own leaves to read what the whole
// build reads.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "lightfield/bucketed_build.h"
#include "lightfield/light_field.h"

namespace lumitree {

struct PartitionPart {
  uint64_t first_cell = 0, end_cell = 0;  // coarse cells [first, end) in Morton order
  uint64_t samples = 0;                   // in those cells
  uint64_t held_samples = 0;              // in those and the halo's: what the part holds
  // Where the plan wrote them (lightfield/part_samples.h): a file name in the plan's folder, and
  // the FNV-1a 64 of the samples' bytes. Empty: the part decodes every view.
  std::string samples_file;
  uint64_t samples_fnv1a64 = 0;
};

struct Partition {
  // 2: parts give their held_samples; 3: they may name their samples' files. Both are read.
  static constexpr int kFormatVersion = 3;
  static constexpr int kOldestFormatRead = 2;

  // What the plan was made from: the dataset's transforms.json (its FNV-1a 64 hash) and the
  // voxel options, which every part must be given again.
  uint64_t transforms_hash = 0;
  double voxel_option_m = 0.0;
  double voxel_scale = 1.0;

  // What the whole build would find: the bounds of every sample's point and the voxel edge.
  Eigen::AlignedBox3d bounds_m;
  double voxel_m = 0.0;
  uint64_t samples = 0;
  uint64_t samples_above_one = 0;  // the 8-bit sensor check's count (fit/terms.h)

  int coarse_levels = 0;  // coarse cells are the grid's cells `levels - coarse_levels` up
  int halo_leaves = 0;    // a part holds the samples of leaves this close to its own
  std::vector<PartitionPart> parts;
  uint64_t file_hash = 0;        // FNV-1a 64 of the file it was read from (not written into it)
  std::filesystem::path folder;  // the folder of that file, where the parts' samples lie

  Result<OctreeGrid> Grid() const { return OctreeGrid::Covering(bounds_m, voxel_m); }
  // The leaves a part holds samples of but does not fit: the coarse cells within the halo of its
  // own (a bitmap over every coarse cell, its own included).
  std::vector<bool> CellsHeld(size_t part, const OctreeGrid& grid) const;
  // The coarse cell of a leaf key, and the first leaf key of a coarse cell.
  uint64_t CellOf(uint64_t key, const OctreeGrid& grid) const { return key >> CellShift(grid); }
  uint64_t FirstKeyOf(uint64_t cell, const OctreeGrid& grid) const {
    return cell << CellShift(grid);
  }

 private:
  int CellShift(const OctreeGrid& grid) const { return 3 * (grid.levels() - coarse_levels); }
};

// The leaves the neighbourhood steps of one leaf read, in leaves along each axis: the surfels'
// growth probes up to `max_reach_voxels` away (plus half a voxel aside), and the neighbours it
// finds there need their own neighbourhood normals, `radius_cells` further.
int HaloLeaves(const LightFieldOptions& options);

// Decodes every train view twice (the bounds and voxel, then the samples per coarse cell) and
// splits the coarse cells into `parts` runs of about equal samples. Samples with a channel above
// `count_above` are counted for the 8-bit sensor check, which is the caller's (fit/terms.h).
// The footprints that choose the voxel go through a scratch file in `scratch_folder`.
// With a `samples_prefix`, the views are decoded once: every sample goes through the scratch
// file instead, and each part's samples, halo included, are written to PartSamplesPath's file
// (each whole or not at all, before the caller writes the plan), which the plan names.
Result<Partition> PlanPartition(const Dataset& ds, const LightFieldOptions& options, int parts,
                                double count_above, const std::filesystem::path& scratch_folder,
                                const std::filesystem::path& samples_prefix = {});
// PREFIX.I.samples, part `part` counting from 0 and I from 1.
std::filesystem::path PartSamplesPath(const std::filesystem::path& prefix, size_t part);

std::string PartitionJson(const Partition& p);
// Fails with one line naming the file and the field.
Result<Partition> ReadPartition(const std::filesystem::path& path);
// The same from the file's text; `name` is the file named in messages.
Result<Partition> ParsePartition(std::string_view text, const std::string& name);
// The plan's own fields against the dataset and options a part is run with.
Status CheckPartitionFits(const Partition& p, const std::filesystem::path& path, const Dataset& ds,
                          const LightFieldOptions& options);

// The light field of one part: the samples of the cells it holds, on the plan's grid, read from
// the part's samples file where the plan wrote one and decoded from the views otherwise. Its leaves
// [own_begin, own_end) are the part's own; LightField::leaf_count() counts the halo's too. With
// `buckets` it is built a bucket at a time, as BuildLightFieldInBuckets builds a whole one.
struct PartLightField {
  LightField lf;
  size_t own_begin = 0, own_end = 0;
};
Result<PartLightField> BuildPartLightField(const Dataset& ds, const LightFieldOptions& options,
                                           const Partition& p, size_t part,
                                           LightFieldTimings* timings = nullptr,
                                           const BucketOptions* buckets = nullptr);

}  // namespace lumitree
