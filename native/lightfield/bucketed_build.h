// The light field built within a memory budget (native/README.md, "Bounded memory"): the samples
// go to a scratch file, are split by Morton-key range into buckets of whole leaves, and each
// bucket is sorted and built on its own. The leaves' own tables (positions, surfels, normals)
// stay in memory; the samples are in memory a bucket at a time, there and in every later stage
// (LightField::ForEachLeafRange). The light field equals BuildLightField's, byte for byte: every
// leaf sees the same samples in the same order, and every neighbourhood step reads the same
// leaf tables. With a SampleSelection it builds one part of a partition the same way.
#pragma once

#include <filesystem>

#include "lightfield/light_field.h"

namespace lumitree {

struct BucketOptions {
  uint64_t max_bucket_samples = 0;       // a bucket holds at most this many (unless one coarse
                                         // cell of 1/64 of the grid per axis holds more)
  std::filesystem::path scratch_folder;  // where the scratch files go (unlinked at once)
  int decode_batch_views = 0;            // LightFieldOptions::decode_batch_views while spilling
};

Result<LightField> BuildLightFieldInBuckets(const Dataset& dataset,
                                            const LightFieldOptions& options,
                                            const BucketOptions& buckets,
                                            LightFieldTimings* timings = nullptr,
                                            const SampleSelection* selection = nullptr);

}  // namespace lumitree
