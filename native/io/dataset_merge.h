// Joining the shards of one capture (native/README.md, "Sharded capture"): `render-dataset
// --shard I/N` renders share I of a capture's views; MergeShards checks that N shards belong to
// the same capture and writes the dataset the capture would have written in one run.
#pragma once

#include <filesystem>
#include <vector>

#include "util/status.h"

namespace lumitree {

struct MergeShardsOptions {
  std::vector<std::filesystem::path> shards;  // dataset folders, each with lumitree.shard
  std::filesystem::path output;               // the dataset folder to write
  bool overwrite = false;                     // replace a non-empty output folder
};

// What MergeShards joined.
struct MergeShardsReport {
  int shards = 0;
  int views = 0;
};

// Checks, before anything is written:
//  - every shard is a valid dataset with a lumitree.shard block, all with one count N, each index
//    1..N exactly once;
//  - everything but the frames, lumitree.shard and lumitree.timing is equal across the shards
//    (scene, cameras, settings, effects, truth), else the first field that differs is named;
//  - each shard holds exactly its views (index n with n % N == I - 1), and together they hold
//    every view of the capture once, each with its file.
// Then writes the output beside itself under a hidden name and renames it into place: frames in
// view order, the views' files hard-linked (copied across filesystems), lumitree.timing summed
// over the shards and no shard block. An error names the file and the field.
Result<MergeShardsReport> MergeShards(const MergeShardsOptions& options);

}  // namespace lumitree
