// lumitree: rendered views -> a compact view-dependent point model -> new views and metrics.
// Parses options into the structs of app/commands.h and calls Run*; nothing else lives here.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <exception>
#include <new>

#include "app/commands.h"
#include "util/allocator.h"
#include "util/atomic_file.h"
#include "util/progress.h"

namespace {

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

int Run(int argc, char** argv) {
  using namespace lumitree;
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

  ReconstructOptions rec;
  std::string method = "auto", background = "median-mad";
  auto* c_rec = app.add_subcommand("reconstruct", "build a model from a dataset's train views");
  c_rec->add_option("dataset", rec.dataset, "dataset folder (with transforms.json)")->required();
  c_rec->add_option("-o,--output", rec.output, "model file to write")->required();
  c_rec
      ->add_option(
          "--method", method,
          "appearance model: auto (per leaf the fewest Phong lobes its samples call for), "
          "phong (the thesis, §3.3: a lobe per detected highlight), intuitive (the thesis, §3.2), "
          "diffuse (background colour only), sh2/sh3 (spherical harmonics, the peer), "
          "raw (keep the direction quadtrees: the reference), global (lights, normals "
          "and materials shared across leaves; highlights where no view looked); auto "
          "also uses the global lobes where it finds lights")
      ->capture_default_str();
  c_rec
      ->add_option("--voxel", rec.light_field.voxel_m,
                   "octree leaf edge in metres; 0 = the median pixel footprint of the train views")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1e6));
  c_rec
      ->add_option("--voxel-scale", rec.light_field.voxel_scale,
                   "multiplies the automatic voxel size")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1e3, /*lo_open=*/true));
  c_rec
      ->add_option("--quadtree-edge", rec.fit.quadtree_edge,
                   "direction quadtree edge lq in elements (power of two)")
      ->capture_default_str()
      ->check(CLI::Range(2, 4096));
  c_rec
      ->add_option(
          "--background", background,
          "background colour estimator: median-mad (robust) or seed-stddev (the thesis, §3.2.1)")
      ->capture_default_str();
  c_rec
      ->add_option("--max-iterations", rec.fit.max_iterations,
                   "cap on Ceres iterations per lobe fit")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c_rec->add_option("--timings", rec.timings_json, "write stage timings to this JSON file");
  std::string quadtree_axis = "z";
  c_rec
      ->add_option("--quadtree-axis", quadtree_axis,
                   "axis of each leaf's direction quadtree: z (the thesis's world +Z) or normal "
                   "(the leaf's estimated normal; not for raw or intuitive)")
      ->capture_default_str()
      ->check(CLI::IsMember({"z", "normal"}));
  std::string lobe_shape = "phong";
  c_rec
      ->add_option(
          "--lobe", lobe_shape,
          "global/auto material lobe: phong (the thesis, §3.3) or blinn-phong (half vector)")
      ->capture_default_str();
  c_rec
      ->add_option("--max-lights", rec.global.lights.max_lights,
                   "global/auto: at most this many lights (1 to 8)")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  c_rec
      ->add_option("--refine-lights-min-exponent", rec.global.light_refine.min_exponent,
                   "global/auto: refine each light's position and size (metres) on the samples "
                   "of the specular materials that see it, when the sharpest of them has at "
                   "least this Phong exponent (above 1e4, the exponent's bound: never)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1e300, /*lo_open=*/true));

  bool no_colour_terms = false;
  c_rec->add_flag("--no-colour-terms", no_colour_terms,
                  "no linear colour term across any leaf's surfel (by default a leaf gets one "
                  "where its samples show a texture or shadow edge, by the information criterion)");
  c_rec
      ->add_option("--surfel-margin", rec.light_field.surface.margin_voxels,
                   "each surfel's rectangle reaches this fraction of a voxel past its outermost "
                   "sample")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 0.5));
  c_rec
      ->add_option("--surfel-reach", rec.light_field.surface.max_reach_voxels,
                   "a surfel's rectangle grows halfway towards the next leaf of its surface "
                   "within this many voxels; none within it: the surface ends there")
      ->capture_default_str()
      ->check(FiniteIn(0.5, 16.0));

  RenderCommandOptions ren;
  auto* c_ren = app.add_subcommand("render", "render dataset cameras from a model");
  c_ren->add_option("model", ren.model, "model file")->required();
  c_ren->add_option("--dataset", ren.dataset, "dataset whose cameras to render")->required();
  c_ren->add_option("--split", ren.split, "train, test or all")->capture_default_str();
  c_ren->add_option("--frame", ren.frames,
                    "frame index in transforms.json (repeatable; overrides --split)");
  c_ren
      ->add_option("-o,--output", ren.output,
                   "OUTDIR: writes OUTDIR/<split>/NNN.exr (linear) and .png (sRGB)")
      ->required();
  c_ren
      ->add_option("--splat-scale", ren.render.splat_scale,
                   "scales every surfel's rectangle about its centre (1: as reconstructed)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 16.0, /*lo_open=*/true));
  bool no_fill = false, no_png = false;
  c_ren->add_flag("--no-fill", no_fill, "do not fill pinholes");
  c_ren->add_flag("--no-png", no_png, "write only the EXR");
  c_ren->add_option("--timings", ren.timings_json,
                    "write rendering time (without file writing) per view as JSON");

  CompareOptions cmp;
  auto* c_cmp = app.add_subcommand("compare", "metrics of rendered views against the ground truth");
  c_cmp->add_option("renders", cmp.renders, "OUTDIR of lumitree render")->required();
  c_cmp->add_option("--dataset", cmp.dataset, "dataset with the ground-truth views")->required();
  c_cmp->add_option("--split", cmp.split, "train, test or all")->capture_default_str();
  c_cmp->add_option("--json", cmp.json, "write per-view and mean metrics as JSON");

  ExportOptions exp;
  auto* c_exp = app.add_subcommand("export", "write the model's points and parameters as PLY");
  c_exp->add_option("model", exp.model, "model file")->required();
  c_exp->add_option("-o,--output", exp.output, "PLY file (binary little-endian)")->required();

  InfoOptions info;
  auto* c_info = app.add_subcommand("info", "print a JSON summary of a model");
  c_info->add_option("model", info.model, "model file")->required();

  NormalsOptions nrm;
  auto* c_nrm = app.add_subcommand(
      "normals", "estimate leaf normals and check them against the dataset's Normal pass (JSON)");
  c_nrm->add_option("dataset", nrm.dataset, "dataset folder with transforms.json")->required();
  c_nrm
      ->add_option("--radius-cells", nrm.radius_cells,
                   "plane-fit neighbourhood: leaves within this many cells per axis")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  c_nrm->add_option("--json", nrm.json, "also write the statistics to this file");

  int threads = 0;
  for (auto* c : {c_rec, c_ren, c_nrm}) {
    c->add_option("--threads", threads, "worker threads; 0 = every core")
        ->capture_default_str()
        ->check(CLI::Range(0, 1024));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a usage error exits 2, as command-line tools do.
    return app.exit(e) == 0 ? 0 : 2;
  }
  Progress::SetEnabled(!quiet);
  Status status = Status::Ok();
  if (*c_rec) {
    auto m = ParseMethod(method);
    auto b = ParseBackgroundEstimator(background);
    if (!m) {
      status = Status::Error("--method: unknown method " + method);
    } else if (!b) {
      status = Status::Error("--background: unknown estimator " + background);
    } else {
      rec.fit.method = *m;
      rec.fit.quadtree_axis =
          quadtree_axis == "normal" ? QuadtreeAxis::kNormal : QuadtreeAxis::kWorldZ;
      if (auto shape = ParseLobeShape(lobe_shape)) {
        rec.global.material_fit.shape = *shape;
      } else {
        status = Status::Error("--lobe: unknown shape " + lobe_shape + " (phong, blinn-phong)");
      }
      rec.fit.background = *b;
      rec.fit.threads = rec.light_field.threads = rec.colour_terms.threads = threads;
      rec.colour_terms.enabled = !no_colour_terms;
      rec.fit.progress = rec.light_field.progress = !quiet;
      if (status.ok()) status = RunReconstruct(rec);
    }
  } else if (*c_ren) {
    ren.render.threads = threads;
    ren.render.fill_pinholes = !no_fill;
    ren.png = !no_png;
    status = RunRender(ren);
  } else if (*c_cmp) {
    status = RunCompare(cmp);
  } else if (*c_exp) {
    status = RunExport(exp);
  } else if (*c_info) {
    status = RunInfo(info);
  } else if (*c_nrm) {
    nrm.threads = threads;
    status = RunNormals(nrm);
  }
  if (!status.ok()) {
    std::fprintf(stderr, "lumitree: error: %s\n", status.message().c_str());
    return 1;
  }
  return 0;
}

}  // namespace

// Every failure is one line and a non-zero exit, even one that no check foresaw.
int main(int argc, char** argv) {
  lumitree::InstallSignalCleanup();  // first, so that a signal never finds outputs unguarded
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
