#include "lightfield/partition.h"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "io/json_fields.h"
#include "lightfield/leaf_build.h"
#include "lightfield/part_samples.h"
#include "util/checksum.h"
#include "util/float_rank.h"
#include "util/read_file.h"
#include "util/scratch_file.h"
#include "util/seconds.h"

namespace lumitree {
namespace {

using json = nlohmann::json;

// Coarse cells as the bounded build's buckets use them: 64 a side at most.
constexpr int kMaxCoarseLevels = 6;

// Marks every cell within `reach` cells of a marked one along each axis (a box of side 2 reach
// + 1), one axis at a time, on a dense cube of `side` cells indexed x + side (y + side z).
void DilateBox(int side, int reach, std::vector<uint8_t>* cells) {
  std::vector<uint8_t> next(cells->size());
  const size_t stride[3] = {1, size_t(side), size_t(side) * side};
  for (int axis = 0; axis < 3; ++axis) {
    std::fill(next.begin(), next.end(), 0);
    for (size_t i = 0; i < cells->size(); ++i) {
      if (!(*cells)[i]) continue;
      const int at = int(i / stride[axis] % side);
      for (int d = std::max(0, at - reach); d <= std::min(side - 1, at + reach); ++d)
        next[size_t(ptrdiff_t(i) + ptrdiff_t(d - at) * ptrdiff_t(stride[axis]))] = 1;
    }
    cells->swap(next);
  }
}

// Closes a part before it would pass its share of the samples, so that N parts of about
// total / N each remain; every part gets at least one occupied cell.
Result<std::vector<PartitionPart>> SplitCells(const std::vector<uint64_t>& count, uint64_t total,
                                              int parts) {
  const uint64_t occupied =
      std::count_if(count.begin(), count.end(), [](uint64_t c) { return c > 0; });
  if (occupied < uint64_t(parts)) {
    return Status::Error("--parts: " + std::to_string(parts) + " parts, but only " +
                         std::to_string(occupied) + " coarse cells hold samples");
  }
  std::vector<PartitionPart> out(1);
  uint64_t before = 0, occupied_left = occupied;
  for (uint64_t cell = 0; cell < count.size(); ++cell) {
    const int k = int(out.size());  // parts open so far
    const uint64_t share = total * uint64_t(k) / uint64_t(parts);
    const bool close = count[cell] > 0 && out.back().samples > 0 && k < parts &&
                       (before + count[cell] > share || occupied_left == uint64_t(parts - k));
    if (close) {
      out.back().end_cell = cell;
      out.push_back({cell, cell, 0, 0, {}, 0});
    }
    out.back().samples += count[cell];
    before += count[cell];
    occupied_left -= count[cell] > 0;
  }
  out.back().end_cell = count.size();
  return out;
}

// Values written in order to a scratch file, and walked back a block at a time: the plan holds
// no 4 bytes a sample (footprints), or, when it writes the parts' samples, it decodes the views
// once (samples).
template <typename T>
class Spill {
 public:
  static constexpr size_t kBlockBytes = size_t{7} << 20;
  static constexpr size_t kBlock = kBlockBytes / sizeof(T);

  explicit Spill(ScratchFile file) : file_(std::move(file)) {}
  Status Append(std::span<const T> values) {
    const Status s = file_.Write(count_ * sizeof(T), values.data(), values.size_bytes());
    count_ += values.size();
    return s;
  }
  // visit(block) for each block of values, in order, until one fails.
  template <typename Visit>
  Status ForEachBlock(Visit&& visit) const {
    std::vector<T> block;
    for (uint64_t first = 0; first < count_; first += kBlock) {
      block.resize(std::min<uint64_t>(kBlock, count_ - first));
      const Status s = file_.Read(first * sizeof(T), block.data(), block.size() * sizeof(T));
      if (!s.ok()) return s;
      if (Status v = visit(std::span<const T>(block)); !v.ok()) return v;
    }
    return Status::Ok();
  }
  // The float of rank `rank` among value_of(x) over the values x, by FloatOfRank's two walks.
  template <typename ValueOf>
  Result<float> OfRank(uint64_t rank, ValueOf&& value_of, int threads) const {
    Status status = Status::Ok();
    const auto for_each = [&](auto&& visit) {
      if (!status.ok()) return;
      status = ForEachBlock([&](std::span<const T> block) {
        ParallelRanges(block.size(), threads, [&](size_t begin, size_t end, int worker) {
          for (size_t i = begin; i < end; ++i)
            visit(worker, static_cast<float>(value_of(block[i])));
        });
        return Status::Ok();
      });
    };
    const std::optional<float> found = FloatOfRank(rank, for_each, WorkerCount(kBlock, threads));
    if (!status.ok()) return status;
    LUMITREE_CHECK(found.has_value());
    return *found;
  }

 private:
  ScratchFile file_;
  uint64_t count_ = 0;
};
using FootprintSpill = Spill<float>;
using SampleSpill = Spill<LightFieldSample>;

// The coarse cell of each of `block`'s samples.
void CellsOf(std::span<const LightFieldSample> block, const std::vector<ViewCamera>& cameras,
             const Partition& p, const OctreeGrid& grid, int threads,
             std::vector<uint32_t>* cells) {
  cells->resize(block.size());
  ParallelFor(block.size(), threads, [&](size_t i) {
    (*cells)[i] = static_cast<uint32_t>(p.CellOf(LeafKeyOf(block[i], cameras, grid), grid));
  });
}

// Pass 1: the bounds of every point, the voxel (the in-memory build's median footprint) and the
// samples above `count_above`. The footprints go through a scratch file in `scratch_folder`,
// unless --voxel gives the voxel; with `all`, every sample goes to it instead.
Status MeasureSamples(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                      const LightFieldOptions& options, double count_above,
                      const std::filesystem::path& scratch_folder, SampleSpill* all, Partition* p) {
  std::optional<FootprintSpill> spill;
  if (!(options.voxel_m > 0.0) && !all) {
    auto file = ScratchFile::Create(scratch_folder);
    if (!file.ok()) return file.status();
    spill.emplace(std::move(file.value()));
  }
  std::vector<float> view_footprints;
  const auto sink = [&](const ViewSamples& v) {
    view_footprints.clear();
    for (const LightFieldSample& x : v.sample) {
      if (spill) view_footprints.push_back(FootprintOf(x, cameras[x.view()]));
      p->samples_above_one += x.rgb().maxCoeff() > count_above;
    }
    p->samples += v.sample.size();
    p->bounds_m.extend(v.bounds);
    if (all) return all->Append(v.sample);
    return spill ? spill->Append(view_footprints) : Status::Ok();
  };
  if (Status s = LoadTrainViews(ds, cameras, options, sink); !s.ok()) return s;
  if (Status s = CheckSampleCount(ds, p->samples); !s.ok()) return s;
  if (options.voxel_m > 0.0) {
    p->voxel_m = options.voxel_m;
    return Status::Ok();
  }
  const auto footprint = [&](const LightFieldSample& x) {
    return FootprintOf(x, cameras[x.view()]);
  };
  const Result<float> median =
      all ? all->OfRank(p->samples / 2, footprint, options.threads)
          : spill->OfRank(
                p->samples / 2, [](float f) { return f; }, options.threads);
  if (!median.ok()) return median.status();
  p->voxel_m = options.voxel_scale * median.value();
  return Status::Ok();
}

// Pass 2: the samples of each coarse cell, from the views decoded again or from `all`.
Result<std::vector<uint64_t>> CountCells(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                                         const LightFieldOptions& options, const Partition& p,
                                         const OctreeGrid& grid, const SampleSpill* all) {
  std::vector<uint64_t> count(size_t{1} << (3 * p.coarse_levels), 0);
  std::vector<uint32_t> cells;
  const auto count_block = [&](std::span<const LightFieldSample> block) {
    CellsOf(block, cameras, p, grid, options.threads, &cells);
    for (uint32_t cell : cells) ++count[cell];
    return Status::Ok();
  };
  const Status s = all ? all->ForEachBlock(count_block)
                       : LoadTrainViews(ds, cameras, options, [&](const ViewSamples& v) {
                           return count_block(v.sample);
                         });
  if (!s.ok()) return s;
  return count;
}

// Pass 3, with `all`: each sample to the file of every part that holds its cell, in the order
// of `all` (view, then pixel), as each part's own decode would keep them.
Status WritePartSamples(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                        const SampleSpill& all, const std::filesystem::path& prefix, int threads,
                        Partition* p) {
  std::vector<std::vector<uint32_t>> parts_of_cell(size_t{1} << (3 * p->coarse_levels));
  std::vector<std::filesystem::path> targets;
  for (size_t part = 0; part < p->parts.size(); ++part) {
    const std::vector<bool> held = p->CellsHeld(part, grid);
    for (size_t cell = 0; cell < held.size(); ++cell) {
      if (held[cell]) parts_of_cell[cell].push_back(static_cast<uint32_t>(part));
    }
    targets.push_back(PartSamplesPath(prefix, part));
  }
  auto writer = PartSamplesWriter::Open(targets);
  if (!writer.ok()) return writer.status();
  std::vector<uint32_t> cells;
  const Status s = all.ForEachBlock([&](std::span<const LightFieldSample> block) {
    CellsOf(block, cameras, *p, grid, threads, &cells);
    for (size_t i = 0; i < block.size(); ++i) {
      for (uint32_t part : parts_of_cell[cells[i]]) {
        if (Status a = writer->Append(part, block[i]); !a.ok()) return a;
      }
    }
    return Status::Ok();
  });
  if (!s.ok()) return s;
  if (Status c = writer->Commit(); !c.ok()) return c;
  for (size_t part = 0; part < p->parts.size(); ++part) {
    LUMITREE_CHECK(writer->count(part) == p->parts[part].held_samples);
    p->parts[part].samples_file = targets[part].filename().string();
    p->parts[part].samples_fnv1a64 = writer->fnv1a64(part);
  }
  return Status::Ok();
}

std::string Hex64(uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof text, "%016" PRIx64, v);
  return text;
}

// obj[key] as 16 lowercase hex digits (the plan's hashes), or a failure; a fallback of 0 when
// absent and not `required`.
uint64_t ReadHex64(JsonFields& r, const json& obj, const char* key, const std::string& field,
                   bool required) {
  if (!required && !obj.contains(key)) return 0;
  const std::string hash = r.String(obj, key, field, {});
  if (r.failed()) return 0;
  if (hash.size() != 16 || hash.find_first_not_of("0123456789abcdef") != hash.npos) {
    r.Fail(field, "expected 16 lowercase hex digits");
    return 0;
  }
  return std::stoull(hash, nullptr, 16);
}

// A part's samples file, if it names one: a plain file name, which the part finds in the plan's
// folder (a path could point a part anywhere).
void ReadSamplesFile(JsonFields& r, const json& part, const std::string& field, PartitionPart* q) {
  if (!part.contains("samples_file")) return;
  q->samples_file = r.String(part, "samples_file", field + ".samples_file", {});
  if (r.failed()) return;
  const std::filesystem::path name(q->samples_file);
  if (q->samples_file.empty() || name.filename() != name || q->samples_file == "." ||
      q->samples_file == "..") {
    return r.Fail(field + ".samples_file", "expected a file name in the plan's folder");
  }
  q->samples_fnv1a64 = ReadHex64(r, part, "samples_fnv1a64", field + ".samples_fnv1a64", true);
}

void ReadVector3(JsonFields& r, const json& doc, const char* key, Eigen::Vector3d* out) {
  const json* v = r.Array(doc, key, key, true);
  if (!v) return;
  if (v->size() != 3) return r.Fail(key, "expected 3 numbers");
  for (int i = 0; i < 3; ++i)
    (*out)(i) = r.NumberValue((*v)[i], std::string(key) + "[" + std::to_string(i) + "]", {});
}

void ReadParts(JsonFields& r, const json& doc, Partition* p) {
  const json* parts = r.Array(doc, "parts", "parts", true);
  if (!parts) return;
  if (parts->empty()) return r.Fail("parts", "expected a non-empty list");
  const int64_t cells = int64_t{1} << (3 * p->coarse_levels);
  uint64_t expected_first = 0, samples = 0;
  for (size_t i = 0; i < parts->size() && !r.failed(); ++i) {
    const std::string field = "parts[" + std::to_string(i) + "]";
    const json& part = (*parts)[i];
    if (!part.is_object()) return r.Fail(field, "expected an object");
    PartitionPart q;
    q.first_cell = r.Integer(part, "first_cell", field + ".first_cell", 0, cells);
    q.end_cell = r.Integer(part, "end_cell", field + ".end_cell", 0, cells);
    q.samples = r.Integer(part, "samples", field + ".samples", 1, int64_t{1} << 32);
    if (r.failed()) return;
    q.held_samples = r.Integer(part, "held_samples", field + ".held_samples", int64_t(q.samples),
                               int64_t(p->samples));
    ReadSamplesFile(r, part, field, &q);
    if (r.failed()) return;
    if (q.first_cell != expected_first || q.end_cell <= q.first_cell) {
      return r.Fail(field, "expected the cells after the previous part's, at least one");
    }
    expected_first = q.end_cell;
    samples += q.samples;
    p->parts.push_back(q);
  }
  if (r.failed()) return;
  if (expected_first != uint64_t(cells)) r.Fail("parts", "the last part must end at the last cell");
  if (samples != p->samples) r.Fail("parts", "their samples must add up to samples");
}

}  // namespace

int HaloLeaves(const LightFieldOptions& options) {
  return int(std::ceil(options.surface.max_reach_voxels + 0.5)) + NormalOptions().radius_cells;
}

std::vector<bool> Partition::CellsHeld(size_t part, const OctreeGrid& grid) const {
  const int side = 1 << coarse_levels;
  const int cell_leaves = 1 << (grid.levels() - coarse_levels);
  const int reach = (halo_leaves + cell_leaves - 1) / cell_leaves;
  std::vector<uint8_t> dense(size_t(side) * side * side, 0);
  for (uint64_t c = parts[part].first_cell; c < parts[part].end_cell; ++c) {
    const Eigen::Vector3i xyz = MortonDecode(c);
    dense[xyz.x() + size_t(side) * (xyz.y() + size_t(side) * xyz.z())] = 1;
  }
  DilateBox(side, reach, &dense);
  std::vector<bool> held(dense.size());
  for (uint64_t c = 0; c < held.size(); ++c) {
    const Eigen::Vector3i xyz = MortonDecode(c);
    held[c] = dense[xyz.x() + size_t(side) * (xyz.y() + size_t(side) * xyz.z())];
  }
  return held;
}

std::filesystem::path PartSamplesPath(const std::filesystem::path& prefix, size_t part) {
  std::filesystem::path out = prefix;
  out += "." + std::to_string(part + 1) + ".samples";
  return out;
}

Result<Partition> PlanPartition(const Dataset& ds, const LightFieldOptions& options, int parts,
                                double count_above, const std::filesystem::path& scratch_folder,
                                const std::filesystem::path& samples_prefix) {
  if (Status s = options.Check(); !s.ok()) return s;
  if (parts < 1) return Status::Error("--parts: expected at least 1");
  const std::vector<ViewCamera> cameras = CamerasOf(ds);
  Partition p;
  p.transforms_hash = ds.transforms_hash;
  p.voxel_option_m = options.voxel_m;
  p.voxel_scale = options.voxel_scale;
  p.halo_leaves = HaloLeaves(options);
  std::optional<SampleSpill> all;
  if (!samples_prefix.empty()) {
    auto file = ScratchFile::Create(scratch_folder);
    if (!file.ok()) return file.status();
    all.emplace(std::move(file.value()));
  }
  SampleSpill* spill = all ? &*all : nullptr;
  if (Status s = MeasureSamples(ds, cameras, options, count_above, scratch_folder, spill, &p);
      !s.ok())
    return s;
  auto grid = p.Grid();
  if (!grid.ok()) return grid.status();
  p.coarse_levels = std::min(grid->levels(), kMaxCoarseLevels);
  auto count = CountCells(ds, cameras, options, p, grid.value(), spill);
  if (!count.ok()) return count.status();
  auto split = SplitCells(count.value(), p.samples, parts);
  if (!split.ok()) return split.status();
  p.parts = std::move(split.value());
  for (size_t part = 0; part < p.parts.size(); ++part) {
    const std::vector<bool> held = p.CellsHeld(part, grid.value());
    for (uint64_t cell = 0; cell < held.size(); ++cell)
      p.parts[part].held_samples += held[cell] ? count.value()[cell] : 0;
  }
  if (spill) {
    const Status s =
        WritePartSamples(cameras, grid.value(), *spill, samples_prefix, options.threads, &p);
    if (!s.ok()) return s;
  }
  return p;
}

std::string PartitionJson(const Partition& p) {
  json parts = json::array();
  for (const PartitionPart& q : p.parts) {
    json part = {{"first_cell", q.first_cell},
                 {"end_cell", q.end_cell},
                 {"samples", q.samples},
                 {"held_samples", q.held_samples}};
    if (!q.samples_file.empty()) {
      part["samples_file"] = q.samples_file;
      part["samples_fnv1a64"] = Hex64(q.samples_fnv1a64);
    }
    parts.push_back(std::move(part));
  }
  const auto vec = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  const json doc = {{"lumitree_partition", Partition::kFormatVersion},
                    {"transforms_fnv1a64", Hex64(p.transforms_hash)},
                    {"voxel_option_m", p.voxel_option_m},
                    {"voxel_scale", p.voxel_scale},
                    {"bounds_min_m", vec(p.bounds_m.min())},
                    {"bounds_max_m", vec(p.bounds_m.max())},
                    {"voxel_m", p.voxel_m},
                    {"samples", p.samples},
                    {"samples_above_one", p.samples_above_one},
                    {"coarse_levels", p.coarse_levels},
                    {"halo_leaves", p.halo_leaves},
                    {"parts", parts}};
  return doc.dump(1) + "\n";
}

Result<Partition> ParsePartition(std::string_view text, const std::string& name) {
  json parsed;
  try {
    parsed = json::parse(text);
  } catch (const json::exception& e) {
    return Status::Error(name + ": not valid JSON (" + e.what() + ")");
  }
  const json* doc = &parsed;
  JsonFields r(name);
  if (!doc->is_object()) return Status::Error(name + ": <root>: expected an object");
  Partition p;
  r.Integer(*doc, "lumitree_partition", "lumitree_partition", Partition::kOldestFormatRead,
            Partition::kFormatVersion);
  p.transforms_hash = ReadHex64(r, *doc, "transforms_fnv1a64", "transforms_fnv1a64", true);
  p.voxel_option_m = r.Number(*doc, "voxel_option_m", "voxel_option_m", {0.0, 1e6});
  p.voxel_scale = r.Number(*doc, "voxel_scale", "voxel_scale", {0.0, 1e3, true});
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  ReadVector3(r, *doc, "bounds_min_m", &lo);
  ReadVector3(r, *doc, "bounds_max_m", &hi);
  if (!r.failed() && !(lo.array() <= hi.array()).all())
    r.Fail("bounds_max_m", "expected each at least bounds_min_m's");
  p.bounds_m = Eigen::AlignedBox3d(lo, hi);
  p.voxel_m = r.Number(*doc, "voxel_m", "voxel_m", {0.0, 1e6, true, true});
  p.samples = r.Integer(*doc, "samples", "samples", 1, int64_t{1} << 32);
  p.samples_above_one = r.Integer(*doc, "samples_above_one", "samples_above_one", 0, p.samples);
  p.coarse_levels = r.Integer(*doc, "coarse_levels", "coarse_levels", 0, kMaxCoarseLevels);
  p.halo_leaves = r.Integer(*doc, "halo_leaves", "halo_leaves", 0, 1 << 16);
  if (!r.failed()) ReadParts(r, *doc, &p);
  if (r.failed()) return r.status();
  auto grid = p.Grid();
  if (!grid.ok()) return Status::Error(name + ": voxel_m: " + grid.status().message());
  if (grid->levels() < p.coarse_levels)
    return Status::Error(name + ": coarse_levels: more than the grid's levels");
  p.file_hash = Fnv1a64(text);
  return p;
}

Result<Partition> ReadPartition(const std::filesystem::path& path) {
  auto text = ReadFileBytes(path, "partition");
  if (!text.ok()) return text.status();
  auto p = ParsePartition(text.value(), path.string());
  if (p.ok()) p->folder = path.has_parent_path() ? path.parent_path() : ".";
  return p;
}

Status CheckPartitionFits(const Partition& p, const std::filesystem::path& path, const Dataset& ds,
                          const LightFieldOptions& options) {
  const std::string name = path.string();
  if (p.transforms_hash != ds.transforms_hash) {
    return Status::Error(name + ": transforms_fnv1a64: planned for another dataset (" +
                         (ds.root / "transforms.json").string() + " hashes to " +
                         Hex64(ds.transforms_hash) + ")");
  }
  if (p.voxel_option_m != options.voxel_m || p.voxel_scale != options.voxel_scale) {
    return Status::Error(name + ": voxel_scale: planned with --voxel " +
                         std::to_string(p.voxel_option_m) + " --voxel-scale " +
                         std::to_string(p.voxel_scale) + "; give the part the same");
  }
  if (HaloLeaves(options) > p.halo_leaves) {
    return Status::Error(name + ": halo_leaves: " + std::to_string(p.halo_leaves) +
                         ", but these surfel options reach " + std::to_string(HaloLeaves(options)) +
                         " leaves; plan the partition with the same --surfel-reach");
  }
  return Status::Ok();
}

Result<PartLightField> BuildPartLightField(const Dataset& ds, const LightFieldOptions& options,
                                           const Partition& p, size_t part,
                                           LightFieldTimings* timings,
                                           const BucketOptions* buckets) {
  LUMITREE_CHECK(part < p.parts.size());
  auto grid = p.Grid();
  if (!grid.ok()) return grid.status();
  const std::vector<bool> held = p.CellsHeld(part, grid.value());
  SampleSelection selection{
      grid.value(), p.voxel_m, [&](uint64_t key) { return held[p.CellOf(key, grid.value())]; }, {}};
  const PartitionPart& q = p.parts[part];
  if (!q.samples_file.empty()) {
    const std::string field = "parts[" + std::to_string(part) + "].samples_file";
    selection.stored = [&, field](const ViewSink& sink) {
      return ReadPartSamples(p.folder / q.samples_file, field, q.held_samples, q.samples_fnv1a64,
                             sink);
    };
  }
  auto lf = buckets ? BuildLightFieldInBuckets(ds, options, *buckets, timings, &selection)
                    : BuildLightField(ds, options, timings, &selection);
  if (!lf.ok()) return lf.status();
  PartLightField out{std::move(lf.value()), 0, 0};
  const std::vector<uint64_t>& keys = out.lf.octree.keys();
  const auto first_leaf = [&](uint64_t cell) -> size_t {
    return std::lower_bound(keys.begin(), keys.end(), p.FirstKeyOf(cell, grid.value())) -
           keys.begin();
  };
  out.own_begin = first_leaf(p.parts[part].first_cell);
  out.own_end = first_leaf(p.parts[part].end_cell);
  return out;
}

}  // namespace lumitree
