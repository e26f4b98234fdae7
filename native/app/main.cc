// lumitree: rendered views -> a compact view-dependent point model -> new views and metrics.
// Parses options into the structs of app/commands.h and calls Run*; nothing else lives here.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <exception>
#include <new>

#include "app/commands.h"
#include "fit/bounds.h"
#include "methods/registry.h"
#include "util/allocator.h"
#include "util/atomic_file.h"
#include "util/progress.h"

namespace {

using namespace lumitree;

// A number option in [lo, hi] (or (lo, hi] when lo_open); unlike CLI::Range, refuses NaN.
CLI::Validator FiniteIn(double lo, double hi, bool lo_open = false) {
  const std::string range = std::string(lo_open ? "(" : "[") + CLI::detail::to_string(lo) + ", " +
                            CLI::detail::to_string(hi) + "]";
  return CLI::Validator(
      [=](const std::string& text) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v) || v > hi ||
            (lo_open ? v <= lo : v < lo)) {
          return "expected a number in " + range + ", got " + text;
        }
        return "";
      },
      "NUMBER in " + range);
}

void AddThreads(CLI::App* c, int* threads) {
  c->add_option("--threads", *threads, "worker threads; 0 = every core")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
}

// reconstruct: its options, and the choices given as words, parsed once CLI11 is done.
struct ReconstructCli {
  ReconstructOptions options;
  std::string method{kDefaultMethod}, background = "median-mad", quadtree_axis = "z",
                                      lobe = "choose";
  bool no_colour_terms = false;
  int threads = 0;
};

// The octree's leaf size, for reconstruct and for the plan of its parts, which must agree.
void AddVoxelOptions(CLI::App* c, LightFieldOptions* o) {
  c->add_option("--voxel", o->voxel_m,
                "octree leaf edge in metres; 0 = the median pixel footprint of the train views")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1e6));
  c->add_option("--voxel-scale", o->voxel_scale, "multiplies the automatic voxel size")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1e3, /*lo_open=*/true));
}

// The dataset, the model, the method and the octree and per-point fit settings.
void AddReconstructFitOptions(CLI::App* c, ReconstructCli* r) {
  c->add_option("dataset", r->options.dataset, "dataset folder (with transforms.json)")->required();
  c->add_option("-o,--output", r->options.output, "model file to write")->required();
  c->add_option("--method", r->method, MethodsHelp())->capture_default_str();
  AddVoxelOptions(c, &r->options.light_field);
  c->add_option("--quadtree-edge", r->options.fit.quadtree_edge,
                "direction quadtree edge lq in elements (power of two)")
      ->capture_default_str()
      ->check(CLI::Range(2, 4096));
  c->add_option(
       "--background", r->background,
       "background colour estimator: median-mad (robust) or seed-stddev (the thesis, §3.2.1)")
      ->capture_default_str();
  c->add_option("--max-iterations", r->options.fit.max_iterations,
                "cap on Ceres iterations per lobe fit")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_option("--timings", r->options.timings_json, "write stage timings to this JSON file");
  c->add_option("--max-memory", r->options.max_memory_mib,
                "memory budget in MiB for samples, leaves and model (not the program's own "
                "~130 MiB); a dataset whose samples exceed it is reconstructed in buckets of "
                "leaves through scratch files beside the model; 0 = half the machine's memory")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t{0}, uint64_t{1} << 40));
  c->add_option("--partition", r->options.partition,
                "fit one part of a partitioned reconstruction: the plan `lumitree dataset "
                "partition` wrote (with the same --voxel, --voxel-scale and --surfel-reach); the "
                "output is then a part file for `lumitree join`; per-point methods only");
  c->add_option("--part", r->options.part, "with --partition: the part to fit, from 1")
      ->check(CLI::Range(size_t{1}, size_t{1} << 20));
  c->add_option("--quadtree-axis", r->quadtree_axis,
                "axis of each leaf's direction quadtree: z (the thesis's world +Z) or normal "
                "(the leaf's estimated normal; not for raw or intuitive)")
      ->capture_default_str()
      ->check(CLI::IsMember({"z", "normal"}));
}

// The scene fit (global, auto) and the surfels.
void AddReconstructSceneOptions(CLI::App* c, ReconstructCli* r) {
  c->add_option("--lobe", r->lobe,
                "global/auto material lobe: choose (each material the one of ggx, phong and "
                "microfacet its held-out views prefer), ggx-or-phong (the same between those "
                "two), ggx (Principled BSDF's microfacet distribution, about the mirror "
                "direction), phong (the thesis, §3.3), blinn-phong (half vector) or microfacet "
                "(Cook-Torrance: GGX with Smith's masking and Schlick's Fresnel)")
      ->capture_default_str();
  c->add_option("--max-lights", r->options.global.lights.max_lights,
                "global/auto: at most this many lights (1 to 8)")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  c->add_option("--refine-lights-min-exponent", r->options.global.light_refine.min_exponent,
                "global/auto: refine each light's position and size (metres) on the samples "
                "of the specular materials that see it, when the sharpest of them has at "
                "least this Phong exponent, keeping it only if it predicts the held-out views "
                "better (above " +
                    CLI::detail::to_string(kMaxMaterialExponent) +
                    ", the materials' exponent bound: never)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1e300, /*lo_open=*/true));

  c->add_option("--min-material-exponent", r->options.global.material_fit.min_exponent,
                "global/auto: a material whose fitted lobe is broader than this Phong exponent "
                "stays diffuse (at 5 the half-width is 31 deg: a diffuse surface brightening "
                "towards grazing angles, not a highlight)")
      ->capture_default_str()
      ->check(FiniteIn(1.0, kMaxMaterialExponent));
  c->add_flag("--no-colour-terms", r->no_colour_terms,
              "no linear colour term across any leaf's surfel (by default a leaf gets one "
              "where its samples show a texture or shadow edge, by the information criterion)");
  c->add_option("--surfel-margin", r->options.light_field.surface.margin_voxels,
                "each surfel's rectangle reaches this fraction of a voxel past its outermost "
                "sample")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 0.5));
  c->add_option("--surfel-reach", r->options.light_field.surface.max_reach_voxels,
                "a surfel's rectangle grows halfway towards the next leaf of its surface "
                "within this many voxels; none within it: the surface ends there")
      ->capture_default_str()
      ->check(FiniteIn(0.5, 16.0));
  AddThreads(c, &r->threads);
}

Status RunReconstructCli(ReconstructCli& r, bool quiet) {
  ReconstructOptions& o = r.options;
  const MethodEntry* method = FindMethod(r.method);
  if (!method)
    return Status::Error("--method: unknown method " + r.method + " (" + MethodNames() + ")");
  const auto background = ParseBackgroundEstimator(r.background);
  if (!background) return Status::Error("--background: unknown estimator " + r.background);
  const bool choose = r.lobe == "choose", either = r.lobe == "ggx-or-phong";
  const auto shape =
      choose || either ? std::optional<LobeShape>(LobeShape::kGgx) : ParseLobeShape(r.lobe);
  if (!shape) {
    return Status::Error("--lobe: unknown shape " + r.lobe +
                         " (choose, ggx-or-phong, ggx, phong, blinn-phong, microfacet)");
  }
  o.fit.method = method->id;
  o.fit.quadtree_axis = r.quadtree_axis == "normal" ? QuadtreeAxis::kNormal : QuadtreeAxis::kWorldZ;
  o.global.material_fit.shape = *shape;
  o.global.material_fit.alternatives.clear();
  if (choose || either) o.global.material_fit.alternatives.push_back(LobeShape::kPhong);
  if (choose) o.global.material_fit.alternatives.push_back(LobeShape::kMicrofacet);
  o.fit.background = *background;
  o.fit.threads = o.light_field.threads = o.colour_terms.threads = r.threads;
  o.colour_terms.enabled = !r.no_colour_terms;
  o.fit.progress = o.light_field.progress = !quiet;
  if (o.partition.empty() != (o.part == 0))
    return Status::Error("--partition and --part: give both or neither");
  return RunReconstruct(o);
}

struct RenderCli {
  RenderCommandOptions options;
  bool no_fill = false, no_png = false;
  int threads = 0;
};

void AddRenderOptions(CLI::App* c, RenderCli* r) {
  c->add_option("model", r->options.model, "model file")->required();
  c->add_option("--dataset", r->options.dataset, "dataset whose cameras to render")->required();
  c->add_option("--split", r->options.split, "train, test or all")->capture_default_str();
  c->add_option("--frame", r->options.frames,
                "frame index in transforms.json (repeatable; overrides --split)");
  c->add_option("-o,--output", r->options.output,
                "OUTDIR: writes OUTDIR/<split>/NNN.exr (linear) and .png (sRGB)")
      ->required();
  c->add_option("--splat-scale", r->options.render.splat_scale,
                "scales every surfel's rectangle about its centre (1: as reconstructed)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 16.0, /*lo_open=*/true));
  c->add_flag("--no-fill", r->no_fill, "do not fill pinholes");
  c->add_flag("--no-png", r->no_png, "write only the EXR");
  c->add_option("--timings", r->options.timings_json,
                "write rendering times (without file writing) as JSON: the mean per view and "
                "each view's, in seconds");
  AddThreads(c, &r->threads);
}

Status RunRenderCli(RenderCli& r) {
  r.options.render.threads = r.threads;
  r.options.render.fill_pinholes = !r.no_fill;
  r.options.png = !r.no_png;
  return RunRender(r.options);
}

void AddCompareOptions(CLI::App* c, CompareOptions* o) {
  c->add_option("renders", o->renders, "OUTDIR of lumitree render")->required();
  c->add_option("--dataset", o->dataset, "dataset with the ground-truth views")->required();
  c->add_option("--split", o->split, "train, test or all")->capture_default_str();
  c->add_option("--json", o->json, "write per-view and mean metrics as JSON");
}

void AddExportOptions(CLI::App* c, ExportOptions* o) {
  c->add_option("model", o->model, "model file")->required();
  c->add_option("-o,--output", o->output, "PLY file (binary little-endian)")->required();
}

void AddInfoOptions(CLI::App* c, InfoOptions* o) {
  c->add_option("model", o->model, "model file")->required();
  c->add_option("--dataset", o->dataset,
                "the capture the model came from: adds \"lights_against_truth\", each light of its "
                "truth block matched with the estimated light nearest it in direction, how far "
                "off that one lies, and the size and shape its shadows measured beside the "
                "true light's");
}

void AddMethodsOptions(CLI::App* c, MethodsOptions* o) {
  c->add_flag("--json", o->json,
              "print the list as JSON: {\"default\", \"methods\": [{\"name\", \"id\", "
              "\"summary\", \"capabilities\"}]}");
}

struct NormalsCli {
  NormalsOptions options;
  int threads = 0;
};

void AddNormalsOptions(CLI::App* c, NormalsCli* r) {
  c->add_option("dataset", r->options.dataset, "dataset folder with transforms.json")->required();
  c->add_option("--radius-cells", r->options.radius_cells,
                "plane-fit neighbourhood: leaves within this many cells per axis")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  c->add_option("--json", r->options.json, "also write the statistics to this file");
  AddThreads(c, &r->threads);
}

void AddDatasetMergeOptions(CLI::App* c, MergeShardsOptions* o) {
  c->add_option("shards", o->shards,
                "the shard folders of one capture (render-dataset --shard I/N), all N of them")
      ->required();
  c->add_option("-o,--output", o->output, "dataset folder to write")->required();
  c->add_flag("--overwrite", o->overwrite, "replace an existing, non-empty output folder");
}

struct PartitionCli {
  PartitionOptions options;
  int threads = 0;
};

void AddDatasetPartitionOptions(CLI::App* c, PartitionCli* r) {
  c->add_option("dataset", r->options.dataset, "dataset folder (with transforms.json)")->required();
  c->add_option("-o,--output", r->options.output, "the plan to write (JSON)")->required();
  c->add_option("--parts", r->options.parts,
                "parts of about equal samples, each a run of the octree's coarse cells")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  c->add_flag("--part-samples", r->options.part_samples,
              "also write each part's samples, halo included, beside the plan (PLAN.I.samples, "
              "28 bytes a sample): the views are decoded once, and each part reads its file "
              "instead of decoding every view");
  AddVoxelOptions(c, &r->options.light_field);  // every part must be given the same
  c->add_option("--surfel-reach", r->options.light_field.surface.max_reach_voxels,
                "as reconstruct's: sets the halo of leaves each part holds beyond its own")
      ->capture_default_str()
      ->check(FiniteIn(0.5, 16.0));
  AddThreads(c, &r->threads);
}

void AddJoinOptions(CLI::App* c, JoinOptions* o) {
  c->add_option("partition", o->partition, "the plan the parts were fitted by")->required();
  c->add_option("parts", o->parts, "the part files (reconstruct --partition ... --part I), all N")
      ->required();
  c->add_option("-o,--output", o->output, "model file to write")->required();
}

// Every subcommand's options, and which subcommand the command line chose.
struct Commands {
  ReconstructCli rec;
  RenderCli ren;
  CompareOptions cmp;
  ExportOptions exp;
  InfoOptions info;
  MethodsOptions mth;
  NormalsCli nrm;
  MergeShardsOptions merge;
  PartitionCli partition;
  JoinOptions join;
  CLI::App *c_rec = nullptr, *c_ren = nullptr, *c_cmp = nullptr, *c_exp = nullptr,
           *c_info = nullptr, *c_mth = nullptr, *c_nrm = nullptr, *c_merge = nullptr,
           *c_partition = nullptr, *c_join = nullptr;
};

void AddCommands(CLI::App* app, Commands* c) {
  c->c_rec = app->add_subcommand("reconstruct", "build a model from a dataset's train views");
  AddReconstructFitOptions(c->c_rec, &c->rec);
  AddReconstructSceneOptions(c->c_rec, &c->rec);
  c->c_ren = app->add_subcommand("render", "render dataset cameras from a model");
  AddRenderOptions(c->c_ren, &c->ren);
  c->c_cmp = app->add_subcommand("compare", "metrics of rendered views against the ground truth");
  AddCompareOptions(c->c_cmp, &c->cmp);
  c->c_exp = app->add_subcommand("export", "write the model's points and parameters as PLY");
  AddExportOptions(c->c_exp, &c->exp);
  c->c_info = app->add_subcommand("info", "print a JSON summary of a model");
  AddInfoOptions(c->c_info, &c->info);
  c->c_mth = app->add_subcommand("methods", "list the reconstruction methods and what each can do");
  AddMethodsOptions(c->c_mth, &c->mth);
  c->c_nrm = app->add_subcommand(
      "normals", "estimate leaf normals and check them against the dataset's Normal pass (JSON)");
  AddNormalsOptions(c->c_nrm, &c->nrm);
  c->c_join = app->add_subcommand(
      "join", "put a model together from the parts of a partitioned reconstruction");
  AddJoinOptions(c->c_join, &c->join);
  CLI::App* dataset = app->add_subcommand("dataset", "work on datasets: merge, partition");
  dataset->require_subcommand(1);
  c->c_merge = dataset->add_subcommand(
      "merge", "join the shards of one capture (render-dataset --shard I/N) into one dataset");
  AddDatasetMergeOptions(c->c_merge, &c->merge);
  c->c_partition = dataset->add_subcommand(
      "partition", "plan a reconstruction in parts that separate processes or machines fit");
  AddDatasetPartitionOptions(c->c_partition, &c->partition);
}

Status RunChosen(Commands& c, bool quiet) {
  c.nrm.options.threads = c.nrm.threads;
  c.partition.options.light_field.threads = c.partition.threads;
  c.partition.options.light_field.progress = !quiet;
  return *c.c_rec         ? RunReconstructCli(c.rec, quiet)
         : *c.c_ren       ? RunRenderCli(c.ren)
         : *c.c_cmp       ? RunCompare(c.cmp)
         : *c.c_exp       ? RunExport(c.exp)
         : *c.c_info      ? RunInfo(c.info)
         : *c.c_mth       ? RunMethods(c.mth)
         : *c.c_nrm       ? RunNormals(c.nrm.options)
         : *c.c_join      ? RunJoin(c.join)
         : *c.c_partition ? RunDatasetPartition(c.partition.options)
                          : RunDatasetMerge(c.merge);
}

int Run(int argc, char** argv) {
  TuneAllocatorForLargeBuffers();
  CLI::App app{
      "lumitree: reconstruct a view-dependent point model from rendered ring views, render new "
      "views from it, and compare them with the ground truth.\n"
      "Typical use:\n"
      "  lumitree reconstruct DATASET -o scene.lumitree --method diffuse\n"
      "  lumitree render scene.lumitree --dataset DATASET -o renders\n"
      "  lumitree compare renders --dataset DATASET --json metrics.json"};
  app.require_subcommand(1);
  // A usage error is one line too, like every other error.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "lumitree: error: " + std::string(e.what()) + " (see --help)\n";
  });
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no progress output on stderr");
  Commands commands;
  AddCommands(&app, &commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a usage error exits 2, as command-line tools do.
    return app.exit(e) == 0 ? 0 : 2;
  }
  Progress::SetEnabled(!quiet);
  if (const Status status = RunChosen(commands, quiet); !status.ok()) {
    std::fprintf(stderr, "lumitree: error: %s\n", status.message().c_str());
    return 1;
  }
  return 0;
}

}  // namespace

// Every failure is one line and a non-zero exit, even one that no check foresaw.
int main(int argc, char** argv) {
  lumitree::RestartWithHugePages(argv);  // before anything is allocated that the restart loses
  lumitree::InstallSignalCleanup();      // before any output exists, so none is left unguarded
  try {
    return Run(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "lumitree: error: out of memory\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lumitree: error: internal: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "lumitree: error: internal: unknown exception\n");
  }
  return 1;
}
