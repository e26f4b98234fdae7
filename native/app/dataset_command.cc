// `lumitree dataset merge`: the shards of one capture joined into one dataset (io/dataset_merge.h).
#include <cstdio>

#include "app/commands.h"
#include "io/dataset_merge.h"
#include "util/progress.h"

namespace lumitree {

Status RunDatasetMerge(const MergeShardsOptions& options) {
  auto report = MergeShards(options);
  if (!report.ok()) return report.status();
  if (Progress::Enabled()) {
    std::fprintf(stderr, "dataset merge: wrote %s (%d views from %d shards)\n",
                 options.output.string().c_str(), report->views, report->shards);
  }
  return Status::Ok();
}

}  // namespace lumitree
