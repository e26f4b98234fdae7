// The samples of a light field kept on disk, a bucket of leaves at a time (native/README.md,
// "Bounded memory"): one scratch file holding the buckets one after another, each a contiguous
// range of leaves in key order, and so of samples.
#pragma once

#include <span>
#include <vector>

#include "lightfield/sample.h"
#include "util/scratch_file.h"

namespace lumitree {

struct SampleBucket {
  size_t leaf_begin = 0, leaf_end = 0;        // leaves [begin, end)
  uint64_t sample_begin = 0, sample_end = 0;  // their samples, [begin, end) of all
  uint64_t size() const { return sample_end - sample_begin; }
};

class SampleBuckets {
 public:
  SampleBuckets(ScratchFile file, std::vector<SampleBucket> buckets)
      : file_(std::move(file)), buckets_(std::move(buckets)) {}

  size_t count() const { return buckets_.size(); }
  const SampleBucket& bucket(size_t b) const { return buckets_[b]; }
  uint64_t samples() const { return buckets_.empty() ? 0 : buckets_.back().sample_end; }
  uint64_t largest() const;  // samples in the largest bucket

  // Replaces `samples` with bucket b's.
  Status Read(size_t b, std::vector<LightFieldSample>* samples) const;
  // Writes bucket b's samples (as many as it holds).
  Status Write(size_t b, std::span<const LightFieldSample> samples) const;

 private:
  ScratchFile file_;
  std::vector<SampleBucket> buckets_;
};

}  // namespace lumitree
