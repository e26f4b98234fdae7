// The subcommands of `lumitree` (README.md, "What the pieces do"). main.cc only parses options into
// these structs and calls Run*; each returns Ok or the one-line error main prints.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "appearance/model.h"
#include "fit/colour_term.h"
#include "fit/fit_model.h"
#include "io/dataset_merge.h"
#include "lightfield/light_field.h"
#include "render/surfel_renderer.h"
#include "scene/global_fit.h"
#include "util/status.h"

namespace lumitree {

struct ReconstructOptions {
  std::filesystem::path dataset;
  std::filesystem::path output;        // the model file
  std::filesystem::path timings_json;  // optional: stage timings as JSON
  LightFieldOptions light_field;
  FitOptions fit;
  GlobalFitOptions global;  // global and auto
  ColourTermOptions colour_terms;
  // The memory budget in MiB for the samples, leaves and model (the process's code and shared
  // libraries not counted); 0 = half of the machine's memory. A dataset whose samples would not
  // fit is built in buckets (native/README.md, "Bounded memory").
  uint64_t max_memory_mib = 0;
  // A part of a partitioned reconstruction (native/README.md, "Parts"): the plan `lumitree
  // dataset partition` wrote, and the part, from 1; the output is then a part file, which
  // `lumitree join` puts together with the others. Parts are built in memory.
  std::filesystem::path partition;
  size_t part = 0;
};
Status RunReconstruct(const ReconstructOptions& options);

struct RenderCommandOptions {
  std::filesystem::path model;
  std::filesystem::path dataset;
  std::string split = "test";    // "train", "test" or "all"
  std::vector<int> frames;       // frame indices in transforms.json; overrides split
  std::filesystem::path output;  // OUTDIR; views go to OUTDIR/<file_path> (+ .png)
  bool png = true;
  std::filesystem::path timings_json;  // optional: rendering vs writing time, per view
  RenderOptions render;
};
Status RunRender(const RenderCommandOptions& options);

struct CompareOptions {
  std::filesystem::path renders;  // OUTDIR of `lumitree render`
  std::filesystem::path dataset;
  std::string split = "test";
  std::filesystem::path json;  // optional
};
Status RunCompare(const CompareOptions& options);

struct ExportOptions {
  std::filesystem::path model;
  std::filesystem::path output;  // .ply
};
Status RunExport(const ExportOptions& options);

struct NormalsOptions {
  std::filesystem::path dataset;
  std::filesystem::path json;  // optional
  int radius_cells = 2;
  int threads = 0;
};
Status RunNormals(const NormalsOptions& options);

struct InfoOptions {
  std::filesystem::path model;
  std::filesystem::path dataset;  // optional: the capture whose truth the lights are held to
};
Status RunInfo(const InfoOptions& options);

struct MethodsOptions {
  bool json = false;  // machine-readable, for the add-on, the sweep and the tests
};
Status RunMethods(const MethodsOptions& options);

Status RunDatasetMerge(const MergeShardsOptions& options);

struct PartitionOptions {
  std::filesystem::path dataset;
  std::filesystem::path output;  // the plan, JSON
  int parts = 2;
  LightFieldOptions light_field;  // the voxel options every part must be given too
  bool part_samples = false;      // also write each part's samples beside the plan
};
Status RunDatasetPartition(const PartitionOptions& options);

struct JoinOptions {
  std::filesystem::path partition;
  std::vector<std::filesystem::path> parts;
  std::filesystem::path output;  // the model
};
Status RunJoin(const JoinOptions& options);

// Frames of `split` ("all" for every frame), or exactly `indices` when given.
Result<std::vector<const DatasetFrame*>> SelectFrames(const Dataset& ds, const std::string& split,
                                                      const std::vector<int>& indices);

}  // namespace lumitree
