#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <string>

#include "app/commands.h"
#include "appearance/model_file.h"
#include "appearance/model_parts.h"
#include "fit/terms.h"
#include "io/dataset.h"
#include "lightfield/bucketed_build.h"
#include "lightfield/leaf_order.h"
#include "lightfield/partition.h"
#include "methods/registry.h"
#include "util/atomic_file.h"
#include "util/output_guard.h"
#include "util/parallel.h"
#include "util/seconds.h"

namespace lumitree {
namespace {

using Clock = std::chrono::steady_clock;

// What one run measured and counted, for the summary lines and --timings.
struct ReconstructRun {
  LightFieldTimings light_field;
  MethodFitReport method;
  ReconstructionTerms terms;
  bool consistent = false;  // the method's scene fit ran (global, auto)
  double fit_s = 0, colour_terms_s = 0, write_s = 0, total_s = 0;
  size_t colour_terms = 0, leaves = 0, samples = 0, views = 0;
  double voxel_m = 0;
  uint64_t budget_mib = 0;
  size_t buckets = 0;  // 0: every sample in memory
  uint64_t largest_bucket = 0;
  // A part of a partitioned reconstruction (--part; 0: the whole): its index from 1, the parts,
  // and the leaves it holds beyond its own (the halo), fitted and then dropped.
  size_t part = 0, parts = 0, halo_leaves = 0;
  std::string part_samples_file;  // what the part's samples were read from; empty: decoded
};

// Peak bytes a sample of the in-memory build costs, leaves included: measured 42-43 on
// glossy_spheres at 13 M and 54 M samples (native/README.md, "Samples"), with a margin.
constexpr uint64_t kInMemoryBytesPerSample = 48;
// What each leaf's own state (its tables, the fit's per-leaf state and the model) costs, which
// is never bucketed: measured ~220 bytes for phong on glossy_spheres at 53.7 M samples
// (native/README.md, "Bounded memory"), with a margin.
constexpr uint64_t kLeafBytes = 240;
// A bucket's sample and its sort key.
constexpr uint64_t kBucketBytesPerSample = sizeof(LightFieldSample) + sizeof(LeafKeyed);
// What decoding holds per pixel of each view in flight (the EXR's channels and the view's
// samples): measured 39 bytes on 256² views (41 MB for two batches of 8), with a margin.
constexpr uint64_t kDecodeBytesPerPixel = 48;

// Views per decode batch within a budget: two batches in flight take at most an eighth of it,
// but never fewer views than threads (which would leave cores idle) or more than the default.
int DecodeBatchViews(const ReconstructOptions& o, const Dataset& ds, uint64_t budget) {
  uint64_t pixels = 1;
  for (const DatasetFrame* f : ds.Split("train"))
    pixels = std::max<uint64_t>(pixels, uint64_t(f->camera.width_px) * f->camera.height_px);
  const uint64_t threads = ResolveThreads(o.light_field.threads);
  const uint64_t fit = budget / 8 / (2 * pixels * kDecodeBytesPerPixel);
  return static_cast<int>(std::clamp<uint64_t>(fit, threads, 4 * threads));
}

uint64_t BudgetBytes(const ReconstructOptions& o) {
  if (o.max_memory_mib > 0) return o.max_memory_mib << 20;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) / 2 : uint64_t{8} << 30;
}

// Every sample in memory when `samples` (what the build may hold) fit the budget; otherwise
// buckets, whose samples and keys take a quarter of it (a scene fit's held samples another quarter,
// the leaves' tables, the fit's state and the model the rest).
std::optional<BucketOptions> PlanBuckets(const ReconstructOptions& o, const Dataset& ds,
                                         uint64_t samples) {
  const uint64_t budget = BudgetBytes(o);
  if (samples * kInMemoryBytesPerSample <= budget) return std::nullopt;
  BucketOptions b;
  b.max_bucket_samples = std::max<uint64_t>(budget / 4 / kBucketBytesPerSample, 4096);
  b.decode_batch_views = DecodeBatchViews(o, ds, budget);
  b.scratch_folder = o.output.has_parent_path() ? o.output.parent_path() : ".";
  return b;
}

// What the run reports of the buckets a light field was built in (nothing for one in memory).
void NoteBuckets(const LightField& lf, ReconstructRun* run) {
  if (!lf.buckets) return;
  run->buckets = lf.buckets->count();
  run->largest_bucket = lf.buckets->largest();
}

// The light field, in memory or in buckets as the budget allows.
Result<LightField> BuildWithinBudget(const ReconstructOptions& o, const Dataset& ds,
                                     ReconstructRun* run) {
  run->budget_mib = BudgetBytes(o) >> 20;
  // A sample for every train pixel, at most.
  const std::optional<BucketOptions> buckets = PlanBuckets(o, ds, TrainPixels(ds));
  auto lf = buckets ? BuildLightFieldInBuckets(ds, o.light_field, *buckets, &run->light_field)
                    : BuildLightField(ds, o.light_field, &run->light_field);
  if (lf.ok()) NoteBuckets(lf.value(), run);
  return lf;
}

// Neither output is an input, both folders exist and are writable, and they differ.
Status CheckOutputs(const ReconstructOptions& o, const Dataset& ds) {
  const std::vector<std::filesystem::path> inputs = ds.Files();
  if (Status s = CheckNotAnInput(o.output, inputs, "-o"); !s.ok()) return s;
  if (Status s = CheckOutputFolder(o.output, "-o"); !s.ok()) return s;
  if (o.timings_json.empty()) return Status::Ok();
  if (Status s = CheckNotAnInput(o.timings_json, inputs, "--timings"); !s.ok()) return s;
  if (Status s = CheckOutputFolder(o.timings_json, "--timings"); !s.ok()) return s;
  if (SameFile(o.timings_json, o.output)) return Status::Error("--timings: is the model file -o");
  return Status::Ok();
}

// Where a refined light is, in words: its place, the way it shines and its size.
std::string WhereLightIs(const SceneLight& l) {
  char where[200];
  if (l.type == LightType::kPoint) {
    std::snprintf(where, sizeof(where), "at (%.3f, %.3f, %.3f) m, radius %.3f m", l.position_m.x(),
                  l.position_m.y(), l.position_m.z(), l.radius_m);
  } else if (l.type == LightType::kArea) {
    std::snprintf(where, sizeof(where),
                  "an area light at (%.3f, %.3f, %.3f) m facing (%.3f, %.3f, %.3f), radius "
                  "%.3f m",
                  l.position_m.x(), l.position_m.y(), l.position_m.z(), l.direction.x(),
                  l.direction.y(), l.direction.z(), l.radius_m);
  } else if (l.type == LightType::kSpot) {
    std::snprintf(where, sizeof(where),
                  "a spot light at (%.3f, %.3f, %.3f) m along (%.3f, %.3f, %.3f), radius %.3f m, "
                  "cone %.1f deg, blend %.2f",
                  l.position_m.x(), l.position_m.y(), l.position_m.z(), l.direction.x(),
                  l.direction.y(), l.direction.z(), l.radius_m,
                  2.0 * std::acos(static_cast<double>(l.spot_cos_half_angle)) * 180.0 / M_PI,
                  l.spot_blend);
  } else {
    std::snprintf(where, sizeof(where), "towards (%.3f, %.3f, %.3f), angular radius %.4f rad",
                  l.direction.x(), l.direction.y(), l.direction.z(), l.angular_radius_rad);
  }
  return where;
}

// The shading's placement of the lights: its cost before and after (as point lights, then with
// the area and spot lights they became), and whether the held-out views kept it.
void PrintShadingPlacement(const GlobalFitReport::Shading& sh) {
  const auto count = [&](LightType t) {
    return std::count_if(sh.result.begin(), sh.result.end(),
                         [t](const SceneLight& l) { return l.type == t; });
  };
  const long areas = count(LightType::kArea), spots = count(LightType::kSpot);
  const bool turned = (areas > 0 || spots > 0) && sh.cost_as_points != sh.cost_after;
  char as[128] = "";
  if (turned) {
    std::string which = areas > 0 ? std::to_string(areas) + " area" : "";
    if (spots > 0) which += (which.empty() ? "" : " and ") + std::to_string(spots) + " spot";
    std::snprintf(as, sizeof(as), " as point lights, %.3g with %s light(s)", sh.cost_after,
                  which.c_str());
  }
  const double cost_after = turned ? sh.cost_as_points : sh.cost_after;
  if (sh.fitted && !sh.judged) {
    std::fprintf(stderr,
                 "reconstruct: lights placed by the diffuse shading of %zu leaves (cost "
                 "%.3g -> %.3g%s): not kept, the shading explains too little\n",
                 sh.leaves, sh.cost_before, cost_after, as);
  } else if (sh.fitted) {
    std::fprintf(stderr,
                 "reconstruct: lights placed by the diffuse shading of %zu leaves (cost "
                 "%.3g -> %.3g%s); %s (held-out cost %.3g -> %.3g)\n",
                 sh.leaves, sh.cost_before, cost_after, as, sh.kept ? "kept" : "not kept",
                 sh.held_out_before, sh.held_out_after);
  }
}

// One line per light whose penumbrae gave it a radius, and whether the held-out views kept it.
void PrintPenumbrae(const GlobalFitReport::Shading& sh) {
  for (size_t k = 0; k < sh.penumbrae.size(); ++k) {
    const PenumbraSize& p = sh.penumbrae[k];
    if (!p.measured) continue;
    std::fprintf(stderr,
                 "reconstruct: light %zu's penumbrae (%zu leaves) give it a radius of %.3f m "
                 "(shading cost %.3g -> %.3g); %s (held-out cost %.3g -> %.3g)\n",
                 k, p.penumbra_leaves, p.radius_m, p.cost_point, p.cost_sized,
                 sh.sizes_kept ? "kept" : "not kept", sh.sized_held_out_before,
                 sh.sized_held_out_after);
    const PenumbraRectangle& r = p.rectangle;
    if (!r.measured) continue;
    std::fprintf(
        stderr,
        "reconstruct: light %zu's penumbrae show a rectangle of %.3f m x %.3f m, its long "
        "side along (%.3f, %.3f, %.3f) (shading cost %.3g; %.3g as the square of its area)\n",
        k, r.long_m, r.short_m, r.long_axis.x(), r.long_axis.y(), r.long_axis.z(), r.cost,
        r.cost_square);
  }
}

// One line per light refinement: where it put the light, and whether the held-out views kept it.
void PrintLightRefinements(const GlobalFitReport& global) {
  for (const auto& r : global.refinements) {
    std::fprintf(stderr,
                 "reconstruct: light %zu refined on %zu samples of %zu material(s): %s; %s "
                 "(held-out cost %.3g -> %.3g)\n",
                 r.light, r.samples, r.materials.size(), WhereLightIs(r.result).c_str(),
                 r.kept ? "kept" : "not kept", r.held_out_before, r.held_out_after);
  }
  PrintShadingPlacement(global.shading);
  PrintPenumbrae(global.shading);
  if (!global.refinements.empty()) {
    std::fprintf(stderr, "reconstruct: light refinement %.2f s with shadows and refits\n",
                 global.light_refine_s);
  }
}

// Specular materials whose lobes agreed, each group fitted as one (scene/material_join.h).
void PrintMaterialJoins(const GlobalFitReport& global) {
  for (const GlobalFitReport::Join& j : global.joins) {
    std::string which;
    for (size_t m : j.materials) which += (which.empty() ? "" : " + ") + std::to_string(m);
    std::fprintf(stderr,
                 "reconstruct: materials %s touch and their lobes agree: %s as one (held-out "
                 "cost %.3g apart, %.3g as one)\n",
                 which.c_str(), j.kept ? "joined" : "not joined", j.held_out_parts,
                 j.held_out_joined);
  }
}

// The lights the diffuse shading alone gave, where the highlights gave none: each one tried.
void PrintShadingSearch(const GlobalFitReport& global) {
  if (!global.shading_searched) return;
  if (global.shading_search.empty()) {
    std::fprintf(stderr,
                 "reconstruct: no highlight shows a light, and no material is large enough for "
                 "its shading to show one\n");
    return;
  }
  for (const ShadingSearchStep& st : global.shading_search) {
    const SceneLight& l = st.light;
    char where[160];
    if (l.type == LightType::kPoint) {
      std::snprintf(where, sizeof(where), "a point light at (%.3f, %.3f, %.3f) m", l.position_m.x(),
                    l.position_m.y(), l.position_m.z());
    } else {
      std::snprintf(where, sizeof(where), "a directional light towards (%.3f, %.3f, %.3f)",
                    l.direction.x(), l.direction.y(), l.direction.z());
    }
    std::fprintf(stderr,
                 "reconstruct: no highlight shows a light; the diffuse shading puts %s: %s "
                 "(held-out leaves' cost %.3g -> %.3g, %.0f%% lower)\n",
                 where, st.kept ? "kept" : "not kept", st.held_out_before, st.held_out_after,
                 100.0 * st.Gain());
  }
}

// How many specular materials keep a reflected environment, as their held-out views chose.
void PrintEnvironments(const GlobalFitReport& global) {
  size_t fitted = 0, kept = 0;
  for (const MaterialEnvironment& e : global.environments) {
    fitted += e.term.present || e.held_out_samples > 0;
    kept += e.kept;
  }
  if (fitted == 0) return;
  std::fprintf(stderr,
               "reconstruct: reflected environment kept by %zu of %zu specular material(s) "
               "(held-out views; %.2f s)\n",
               kept, fitted, global.environment_s);
}

// auto: how many materials keep each kind of lobe, as their held-out views chose.
void PrintLobeChoices(const GlobalFitReport& global) {
  if (global.lobe_choices.empty()) return;
  size_t count[3] = {0, 0, 0};
  for (const LobeChoice& c : global.lobe_choices)
    count[static_cast<size_t>(c.chosen)] += c.leaves > 0;
  std::fprintf(stderr,
               "reconstruct: by their held-out views, %zu material(s) keep the scene's lobes, %zu "
               "their per-point lobes and %zu none (the leaves in no material count as one; "
               "%.2f s)\n",
               count[size_t(LobeSource::kScene)], count[size_t(LobeSource::kPerPoint)],
               count[size_t(LobeSource::kNone)], global.lobe_choice_s);
}

// The buckets of a bounded run, and a warning where the leaves' own state, which is never
// bucketed, took most of the budget.
void PrintBuckets(const ReconstructRun& r) {
  if (r.buckets == 0) return;
  std::fprintf(stderr,
               "reconstruct: %zu buckets of at most %llu samples, through scratch files "
               "(--max-memory %llu MiB)\n",
               r.buckets, (unsigned long long)r.largest_bucket, (unsigned long long)r.budget_mib);
  // The leaves' state beside a bucket (a quarter of the budget) and a scene fit's held samples
  // (another quarter), against the budget and the 20% it may pass by.
  const uint64_t leaf_mib = (r.leaves * kLeafBytes) >> 20;
  const uint64_t shares_mib = r.budget_mib / 4 * (r.consistent ? 2 : 1);
  if (leaf_mib + shares_mib > r.budget_mib * 6 / 5) {
    std::fprintf(stderr,
                 "reconstruct: warning: the %zu leaves' own state (about %llu MiB) is not "
                 "bucketed and leaves too little of the budget; the peak may pass it\n",
                 r.leaves, (unsigned long long)leaf_mib);
  }
}

// The summary lines on stderr (they stay with --quiet, which silences only progress).
void PrintSummary(const ReconstructOptions& o, const ReconstructRun& r) {
  const FitReport& f = r.method.fit;
  if (f.solves > 0) {
    std::fprintf(stderr,
                 "reconstruct: %llu of %llu leaves flat (not fitted), %llu lobe solves, %llu "
                 "fallbacks to fewer lobes, %llu lobes dropped by BIC\n",
                 (unsigned long long)f.skipped_flat, (unsigned long long)f.leaves,
                 (unsigned long long)f.solves, (unsigned long long)f.fallbacks,
                 (unsigned long long)f.rejected_by_bic);
  }
  if (r.consistent) {
    const GlobalFitReport& g = r.method.global;
    std::fprintf(stderr,
                 "reconstruct: %zu highlight rays -> %zu light(s), %zu dropped (no specular "
                 "material sees them); %zu materials, %zu specular; "
                 "%zu leaves with global lobes; normals %.2f s, lights %.2f s, materials %.2f s, "
                 "shadows %.2f s, material fit %.2f s\n",
                 g.rays, g.lights.size(), g.lights_dropped, g.materials, g.specular_materials,
                 g.leaves_with_global_lobes, g.normals_s, g.lights_s, g.materials_s, g.visibility_s,
                 g.material_fit_s);
    PrintMaterialJoins(g);
    // The shading's search came before any refinement of the lights it found.
    PrintShadingSearch(g);
    PrintLightRefinements(g);
    PrintLobeChoices(g);
    PrintEnvironments(g);
  }
  PrintBuckets(r);
  for (const std::string& note : r.terms.notes)
    std::fprintf(stderr, "reconstruct: %s\n", note.c_str());
  if (r.part > 0) {
    std::fprintf(stderr,
                 "reconstruct: part %zu/%zu of %s: its own leaves below, and %zu leaves of the "
                 "halo fitted for their neighbours and dropped; samples %s\n",
                 r.part, r.parts, o.partition.string().c_str(), r.halo_leaves,
                 r.part_samples_file.empty() ? "decoded from every view"
                                             : ("read from " + r.part_samples_file).c_str());
  }
  std::fprintf(stderr,
               "reconstruct: %zu leaves from %zu samples of %zu views, voxel %.4g m, method %s; "
               "%zu leaves with a colour term; load %.2f s, octree %.2f s, fit %.2f s, colour "
               "terms %.2f s, write %.2f s\n",
               r.leaves, r.samples, r.views, r.voxel_m,
               std::string(MethodName(o.fit.method)).c_str(), r.colour_terms, r.light_field.load_s,
               r.light_field.octree_s, r.fit_s, r.colour_terms_s, r.write_s);
}

nlohmann::json TimingsJson(const ReconstructOptions& o, const ReconstructRun& r) {
  nlohmann::json j = {{"load_s", r.light_field.load_s},
                      {"octree_s", r.light_field.octree_s},
                      {"fit_s", r.fit_s},
                      {"colour_terms_s", r.colour_terms_s},
                      {"colour_terms", r.colour_terms},
                      {"write_s", r.write_s},
                      {"total_s", r.total_s},
                      {"leaves", r.leaves},
                      {"samples", r.samples},
                      {"voxel_m", r.voxel_m},
                      {"method", MethodName(o.fit.method)},
                      {"fit", r.method.fit.ToJson()},
                      {"terms", r.terms.ToJson()},
                      {"max_memory_mib", r.budget_mib},
                      {"buckets", r.buckets},
                      {"largest_bucket_samples", r.largest_bucket}};
  if (r.consistent) j["global"] = r.method.global.ToJson();
  if (r.part > 0)
    j["part"] = {
        {"index", r.part},
        {"parts", r.parts},
        {"halo_leaves", r.halo_leaves},
        {"samples_file", r.part_samples_file.empty() ? nlohmann::json(nullptr)
                                                     : nlohmann::json(r.part_samples_file)}};
  return j;
}

// The options with the terms the dataset's effects call for (fit/terms.h).
ReconstructOptions WithTerms(ReconstructOptions o, const ReconstructionTerms& terms) {
  o.fit.clip_level = terms.clip_level;
  o.global.visibility.trace_shadows = terms.shadow_rays;
  o.global.fit_environment = terms.environment;
  const double clip = terms.clip_level.value_or(kNoClip);
  o.global.material_fit.clip_level = o.global.light_refine.clip_level = clip;
  return o;
}

// The light field's model by the method's own fit (methods/registry.h), with the terms the
// dataset's effects call for (`choose_terms`), then the colour terms across the surfels.
Result<Model> FitAll(const ReconstructOptions& options,
                     const std::function<Result<ReconstructionTerms>()>& choose_terms,
                     const MethodEntry& method, const LightField& lf, ReconstructRun* r) {
  const auto t_fit = Clock::now();
  auto terms = choose_terms();
  if (!terms.ok()) return terms.status();
  r->terms = terms.value();
  ReconstructOptions o = WithTerms(options, r->terms);
  // In buckets, the scene fit holds its glossy materials' samples in a quarter of the budget.
  if (r->buckets > 0)
    o.global.max_resident_samples = BudgetBytes(options) / 4 / sizeof(LightFieldSample);
  r->consistent = method.capabilities.scene_fit;
  auto model = method.fit(lf, o.fit, o.global, &r->method);
  if (!model.ok()) return model.status();
  // The model records its terms; the raw model of the same light field would record them too.
  model->raw_bytes += r->terms.PayloadBytes() - model->terms.PayloadBytes();
  model->terms = r->terms;
  r->fit_s = SecondsSince(t_fit);
  const auto t_terms = Clock::now();
  auto colour_terms = FitColourTerms(lf, o.colour_terms, &model.value());
  if (!colour_terms.ok()) return colour_terms.status();
  r->colour_terms = colour_terms.value();
  r->colour_terms_s = SecondsSince(t_terms);
  return model;
}

// The light field and its model. The light field (its samples, or its buckets' files, and its
// leaf tables) is freed on return, before the model is encoded beside it.
Result<Model> BuildAndFit(const ReconstructOptions& o, const Dataset& ds, const MethodEntry& method,
                          ReconstructRun* run) {
  auto lf = BuildWithinBudget(o, ds, run);
  if (!lf.ok()) return lf.status();
  run->samples = lf->sample_count();
  run->views = lf->views;
  run->voxel_m = lf->voxel_m;
  return FitAll(
      o, [&] { return ChooseTerms(ds.effects, lf.value()); }, method, lf.value(), run);
}

// The whole model's file: built, fitted and encoded once the light field is freed.
Result<std::string> BuildFitEncode(const ReconstructOptions& o, const Dataset& ds,
                                   const MethodEntry& method, ReconstructRun* run) {
  auto model = BuildAndFit(o, ds, method, run);
  if (!model.ok()) return model.status();
  run->leaves = model->leaf_count();
  const auto t_write = Clock::now();
  auto bytes = EncodeModel(o.output, model.value());
  run->write_s = SecondsSince(t_write);
  return bytes;
}

// One part of a partitioned reconstruction (lightfield/partition.h): the light field of its
// cells and their halo, fitted with the terms of all samples; the file holds its own leaves.
Result<std::string> BuildFitEncodePart(const ReconstructOptions& o, const Dataset& ds,
                                       const MethodEntry& method, ReconstructRun* run) {
  auto p = ReadPartition(o.partition);
  if (!p.ok()) return p.status();
  if (Status s = CheckPartitionFits(p.value(), o.partition, ds, o.light_field); !s.ok()) return s;
  if (o.part < 1 || o.part > p->parts.size()) {
    return Status::Error("--part: expected 1 to " + std::to_string(p->parts.size()) + " (" +
                         o.partition.string() + " has " + std::to_string(p->parts.size()) +
                         " parts)");
  }
  run->budget_mib = BudgetBytes(o) >> 20;
  const std::optional<BucketOptions> buckets =
      PlanBuckets(o, ds, p->parts[o.part - 1].held_samples);
  auto part = BuildPartLightField(ds, o.light_field, p.value(), o.part - 1, &run->light_field,
                                  buckets ? &*buckets : nullptr);
  if (!part.ok()) return part.status();
  const LightField& lf = part->lf;
  NoteBuckets(lf, run);
  run->views = lf.views;
  run->voxel_m = lf.voxel_m;
  const auto above = [&]() -> Result<uint64_t> { return p->samples_above_one; };
  auto model = FitAll(
      o, [&] { return ChooseTerms(ds.effects, above); }, method, lf, run);
  if (!model.ok()) return model.status();
  const auto t_write = Clock::now();
  const size_t begin = part->own_begin, end = part->own_end;
  run->samples = lf.leaf_offset[end] - lf.leaf_offset[begin];
  auto own = CutModel(model.value(), begin, end, run->samples);
  if (!own.ok()) return own.status();
  run->colour_terms = own->surfels.colour_terms();
  const std::vector<uint32_t>& elements = run->method.fit.quadtree_elements;
  LUMITREE_CHECK(elements.size() == lf.leaf_count());
  ModelPart file{uint32_t(o.part - 1), uint32_t(p->parts.size()), p->file_hash,
                 std::accumulate(elements.begin() + begin, elements.begin() + end, uint64_t{0}),
                 std::move(own.value())};
  run->part = o.part;
  run->parts = p->parts.size();
  run->leaves = end - begin;
  run->halo_leaves = lf.leaf_count() - run->leaves;
  run->part_samples_file = p->parts[o.part - 1].samples_file;
  auto bytes = EncodeModelPart(o.output, file);
  run->write_s = SecondsSince(t_write);
  return bytes;
}

}  // namespace

Status RunReconstruct(const ReconstructOptions& o) {
  const MethodEntry* method = FindMethod(o.fit.method);
  if (!method) return Status::Error("--method: unknown method");
  if (Status s = o.fit.Check(); !s.ok()) return s;
  if (Status s = CheckMethodOptions(*method, o.fit); !s.ok()) return s;
  if (Status s = o.light_field.Check(); !s.ok()) return s;
  if (!o.partition.empty() && method->capabilities.scene_fit) {
    std::string per_point;
    for (const MethodEntry& m : Methods()) {
      if (!m.capabilities.scene_fit)
        per_point += (per_point.empty() ? "" : ", ") + std::string(m.name);
    }
    return Status::Error("--partition: --method " + std::string(MethodName(o.fit.method)) +
                         " fits lights and materials across the whole scene and cannot be "
                         "reconstructed in parts; give a per-point method (" +
                         per_point + ")");
  }
  const auto t0 = Clock::now();
  auto ds = LoadDataset(o.dataset);
  if (!ds.ok()) return ds.status();
  if (ds->shard) {
    // A model of one share of the views would be a different model; a user who wants one can
    // capture fewer views.
    return Status::Error((o.dataset / "transforms.json").string() + ": lumitree.shard: share " +
                         std::to_string(ds->shard->index) + "/" + std::to_string(ds->shard->count) +
                         " of a capture; join the shards first (lumitree dataset merge)");
  }
  if (Status s = CheckOutputs(o, ds.value()); !s.ok()) return s;
  // Both outputs are written to temporary files, and the model is renamed into place last, so
  // that a failing --timings never leaves a model (or replaces an older one).
  AtomicFile model_file(o.output);
  std::optional<AtomicFile> timings_file;
  if (!o.timings_json.empty()) timings_file.emplace(o.timings_json);
  ReconstructRun run;
  auto bytes = o.partition.empty() ? BuildFitEncode(o, ds.value(), *method, &run)
                                   : BuildFitEncodePart(o, ds.value(), *method, &run);
  if (!bytes.ok()) return bytes.status();
  const auto t_write = Clock::now();
  if (Status s = WriteBytes(model_file, bytes.value()); !s.ok()) return s;
  run.write_s += SecondsSince(t_write);
  run.total_s = SecondsSince(t0);
  if (timings_file) {
    if (Status s = WriteBytes(*timings_file, TimingsJson(o, run).dump(1) + "\n"); !s.ok()) return s;
    if (Status s = timings_file->Commit(); !s.ok()) return s;
  }
  if (Status s = model_file.Commit(); !s.ok()) return s;
  PrintSummary(o, run);  // only for a run whose outputs all exist: a failure is one line
  return Status::Ok();
}

}  // namespace lumitree
