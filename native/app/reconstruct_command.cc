#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/commands.h"
#include "appearance/model_file.h"
#include "io/dataset.h"
#include "util/atomic_file.h"
#include "util/output_guard.h"

namespace lumitree {

Status RunReconstruct(const ReconstructOptions& o) {
  using Clock = std::chrono::steady_clock;
  if (Status s = o.fit.Check(); !s.ok()) return s;
  if (Status s = o.light_field.Check(); !s.ok()) return s;
  const auto t0 = Clock::now();
  auto ds = LoadDataset(o.dataset);
  if (!ds.ok()) return ds.status();
  const std::vector<std::filesystem::path> inputs = ds->Files();
  if (Status s = CheckNotAnInput(o.output, inputs, "-o"); !s.ok()) return s;
  if (Status s = CheckOutputFolder(o.output, "-o"); !s.ok()) return s;
  if (!o.timings_json.empty()) {
    if (Status s = CheckNotAnInput(o.timings_json, inputs, "--timings"); !s.ok()) return s;
    if (Status s = CheckOutputFolder(o.timings_json, "--timings"); !s.ok()) return s;
    if (SameFile(o.timings_json, o.output)) return Status::Error("--timings: is the model file -o");
  }
  // Both outputs are written to temporary files, and the model is renamed into place last, so
  // that a failing --timings never leaves a model (or replaces an older one).
  AtomicFile model_file(o.output);
  std::optional<AtomicFile> timings_file;
  if (!o.timings_json.empty()) timings_file.emplace(o.timings_json);
  LightFieldTimings lt;
  auto lf = BuildLightField(ds.value(), o.light_field, &lt);
  if (!lf.ok()) return lf.status();
  const auto t_fit = Clock::now();
  FitReport report;
  GlobalFitReport global;
  const bool consistent = o.fit.method == Method::kGlobal || o.fit.method == Method::kAuto;
  auto model = consistent ? FitGlobalModel(lf.value(), o.fit, o.global, &report, &global)
                          : FitModel(lf.value(), o.fit, &report);
  if (!model.ok()) return model.status();
  const double fit_s = std::chrono::duration<double>(Clock::now() - t_fit).count();
  const auto t_terms = Clock::now();
  const size_t colour_terms = FitColourTerms(lf.value(), o.colour_terms, &model.value());
  const double colour_terms_s = std::chrono::duration<double>(Clock::now() - t_terms).count();
  const auto t_write = Clock::now();
  auto bytes = EncodeModel(o.output, model.value());
  if (!bytes.ok()) return bytes.status();
  if (Status s = WriteBytes(model_file, bytes.value()); !s.ok()) return s;
  const double write_s = std::chrono::duration<double>(Clock::now() - t_write).count();
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (report.solves > 0) {
    std::fprintf(stderr,
                 "reconstruct: %llu of %llu leaves flat (not fitted), %llu lobe solves, %llu "
                 "fallbacks to fewer lobes, %llu lobes dropped by BIC\n",
                 (unsigned long long)report.skipped_flat, (unsigned long long)report.leaves,
                 (unsigned long long)report.solves, (unsigned long long)report.fallbacks,
                 (unsigned long long)report.rejected_by_bic);
  }
  if (consistent) {
    std::fprintf(stderr,
                 "reconstruct: %zu highlight rays -> %zu light(s), %zu dropped (no specular "
                 "material sees them); %zu materials, %zu specular; "
                 "%zu leaves with global lobes; normals %.2f s, lights %.2f s, materials %.2f s, "
                 "shadows %.2f s, material fit %.2f s\n",
                 global.rays, global.lights.size(), global.lights_dropped, global.materials,
                 global.specular_materials, global.leaves_with_global_lobes, global.normals_s,
                 global.lights_s, global.materials_s, global.visibility_s, global.material_fit_s);
    for (const auto& r : global.refinements) {
      const SceneLight& l = r.result;
      if (l.type == LightType::kPoint) {
        std::fprintf(stderr,
                     "reconstruct: light %zu refined on %zu samples of %zu material(s): at (%.3f, "
                     "%.3f, %.3f) m, radius %.3f m (%.2f s with shadows and refits)\n",
                     r.light, r.samples, r.materials.size(), l.position_m.x(), l.position_m.y(),
                     l.position_m.z(), l.radius_m, global.light_refine_s);
      } else {
        std::fprintf(
            stderr,
            "reconstruct: light %zu refined on %zu samples of %zu material(s): towards "
            "(%.3f, %.3f, %.3f), angular radius %.4f rad (%.2f s with shadows and refits)\n",
            r.light, r.samples, r.materials.size(), l.direction.x(), l.direction.y(),
            l.direction.z(), l.angular_radius_rad, global.light_refine_s);
      }
    }
  }
  std::fprintf(
      stderr,
      "reconstruct: %zu leaves from %zu samples of %zu views, voxel %.4g m, method %s; "
      "%zu leaves with a colour term; load %.2f s, octree %.2f s, fit %.2f s, colour terms "
      "%.2f s, write %.2f s\n",
      model->leaf_count(), lf->samples.size(), lf->views, lf->voxel_m,
      std::string(MethodName(o.fit.method)).c_str(), colour_terms, lt.load_s, lt.octree_s, fit_s,
      colour_terms_s, write_s);
  if (!o.timings_json.empty()) {
    nlohmann::json j = {{"load_s", lt.load_s},
                        {"octree_s", lt.octree_s},
                        {"fit_s", fit_s},
                        {"colour_terms_s", colour_terms_s},
                        {"colour_terms", colour_terms},
                        {"write_s", write_s},
                        {"total_s", total_s},
                        {"leaves", model->leaf_count()},
                        {"samples", lf->samples.size()},
                        {"voxel_m", lf->voxel_m},
                        {"method", MethodName(o.fit.method)},
                        {"fit", report.ToJson()}};
    if (consistent) j["global"] = global.ToJson();
    if (Status s = WriteBytes(*timings_file, j.dump(1) + "\n"); !s.ok()) return s;
    if (Status s = timings_file->Commit(); !s.ok()) return s;
  }
  return model_file.Commit();
}

}  // namespace lumitree
