#include "lightfield/sample_buckets.h"

#include <algorithm>

#include "util/check.h"

namespace lumitree {

uint64_t SampleBuckets::largest() const {
  uint64_t most = 0;
  for (const SampleBucket& b : buckets_) most = std::max(most, b.size());
  return most;
}

Status SampleBuckets::Read(size_t b, std::vector<LightFieldSample>* samples) const {
  const SampleBucket& bucket = buckets_[b];
  // Exactly the bucket's size: a reused, larger array would hold memory the budget counts.
  *samples = {};
  samples->resize(bucket.size());
  return file_.Read(bucket.sample_begin * sizeof(LightFieldSample), samples->data(),
                    samples->size() * sizeof(LightFieldSample));
}

Status SampleBuckets::Write(size_t b, std::span<const LightFieldSample> samples) const {
  const SampleBucket& bucket = buckets_[b];
  LUMITREE_CHECK(samples.size() == bucket.size());
  return file_.Write(bucket.sample_begin * sizeof(LightFieldSample), samples.data(),
                     samples.size_bytes());
}

}  // namespace lumitree
