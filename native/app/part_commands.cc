// `lumitree dataset partition` and `lumitree join`: the plan of a reconstruction in parts, and
// its model put together from the parts (native/README.md, "Parts"); `reconstruct --partition
// PLAN --part I` fits one part (app/reconstruct_command.cc).
#include <cstdio>

#include "app/commands.h"
#include "appearance/model_parts.h"
#include "fit/terms.h"
#include "lightfield/partition.h"
#include "methods/model_reader.h"
#include "util/atomic_file.h"
#include "util/output_guard.h"
#include "util/progress.h"
#include "util/read_file.h"

namespace lumitree {
namespace {

Result<ModelPart> ReadPart(const std::filesystem::path& path) {
  auto bytes = ReadFileBytes(path, "part");
  if (!bytes.ok()) return bytes.status();
  return DecodeModelPart(bytes.value(), path.string());
}

// Every part of the plan once, made from it; in part order.
Result<std::vector<ModelPart>> ReadParts(const JoinOptions& o, const Partition& plan) {
  std::vector<ModelPart> parts(plan.parts.size());
  std::vector<bool> seen(plan.parts.size(), false);
  for (const std::filesystem::path& path : o.parts) {
    auto part = ReadPart(path);
    if (!part.ok()) return part.status();
    const std::string name = path.string();
    if (part->partition_hash != plan.file_hash || part->count != plan.parts.size()) {
      return Status::Error(name + ": a part of another partition than " + o.partition.string());
    }
    if (seen[part->index]) {
      return Status::Error(name + ": part " + std::to_string(part->index + 1) + " given twice");
    }
    seen[part->index] = true;
    parts[part->index] = std::move(part.value());
  }
  for (size_t i = 0; i < seen.size(); ++i) {
    if (!seen[i]) {
      return Status::Error(o.partition.string() + ": part " + std::to_string(i + 1) + " of " +
                           std::to_string(seen.size()) + " not given");
    }
  }
  return parts;
}

}  // namespace

Status RunDatasetPartition(const PartitionOptions& o) {
  auto ds = LoadDataset(o.dataset);
  if (!ds.ok()) return ds.status();
  if (ds->shard) {
    return Status::Error((o.dataset / "transforms.json").string() +
                         ": lumitree.shard: one share of a capture; join the shards first "
                         "(lumitree dataset merge)");
  }
  if (Status s = CheckNotAnInput(o.output, ds->Files(), "-o"); !s.ok()) return s;
  if (Status s = CheckOutputFolder(o.output, "-o"); !s.ok()) return s;
  // The plan's scratch file goes beside the plan, as a reconstruction's beside its model.
  const std::filesystem::path scratch = o.output.has_parent_path() ? o.output.parent_path() : ".";
  // The parts' samples are whole before the plan that names them appears.
  const std::filesystem::path samples_prefix = o.part_samples ? o.output : std::filesystem::path();
  auto plan =
      PlanPartition(ds.value(), o.light_field, o.parts, kSensorCountAbove, scratch, samples_prefix);
  if (!plan.ok()) return plan.status();
  if (Status s = WriteFileAtomically(o.output, PartitionJson(plan.value())); !s.ok()) return s;
  std::fprintf(stderr,
               "dataset partition: wrote %s: %zu parts of %llu samples in all (voxel %.4g m; "
               "each holds a halo of %d leaves beyond its own)\n",
               o.output.string().c_str(), plan->parts.size(), (unsigned long long)plan->samples,
               plan->voxel_m, plan->halo_leaves);
  if (o.part_samples) {
    uint64_t held = 0;
    for (const PartitionPart& q : plan->parts) held += q.held_samples;
    std::fprintf(stderr,
                 "dataset partition: wrote each part's samples beside it (%s ... %s): %llu in "
                 "all with the halos, %.1f MiB\n",
                 PartSamplesPath(o.output, 0).filename().string().c_str(),
                 PartSamplesPath(o.output, plan->parts.size() - 1).filename().string().c_str(),
                 (unsigned long long)held,
                 double(held * sizeof(LightFieldSample)) / double(1 << 20));
  }
  return Status::Ok();
}

Status RunJoin(const JoinOptions& o) {
  auto plan = ReadPartition(o.partition);
  if (!plan.ok()) return plan.status();
  std::vector<std::filesystem::path> inputs = o.parts;
  inputs.push_back(o.partition);
  if (Status s = CheckNotAnInput(o.output, inputs, "-o"); !s.ok()) return s;
  if (Status s = CheckOutputFolder(o.output, "-o"); !s.ok()) return s;
  auto parts = ReadParts(o, plan.value());
  if (!parts.ok()) return parts.status();
  uint64_t elements = 0;
  for (const ModelPart& p : parts.value()) elements += p.quadtree_elements;
  auto model = JoinModels(parts.value(), elements);
  if (!model.ok()) return Status::Error(o.partition.string() + ": " + model.status().message());
  if (model->sample_count != plan->samples) {
    return Status::Error(o.partition.string() + ": samples: the plan has " +
                         std::to_string(plan->samples) + ", its parts " +
                         std::to_string(model->sample_count));
  }
  if (Status s = WriteModel(o.output, model.value()); !s.ok()) return s;
  std::fprintf(stderr, "join: wrote %s: %zu leaves from %zu parts\n", o.output.string().c_str(),
               model->leaf_count(), o.parts.size());
  return Status::Ok();
}

}  // namespace lumitree
