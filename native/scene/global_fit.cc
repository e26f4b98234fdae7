#include "scene/global_fit.h"

#include <algorithm>
#include <chrono>

#include "appearance/lobe_appearance.h"
#include "scene/light_rays.h"
#include "util/parallel.h"

namespace lumitree {
namespace {

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<std::vector<PhongLobe>> PerLeafLobes(const Appearance& a, size_t leaves) {
  std::vector<std::vector<PhongLobe>> out(leaves);
  if (const auto* lobes = dynamic_cast<const LobeAppearance*>(&a)) {
    for (size_t i = 0; i < leaves; ++i) {
      for (size_t k = 0; k < lobes->LobeCount(i); ++k) out[i].push_back(lobes->lobe(i, k));
    }
  } else if (const auto* g = dynamic_cast<const GlobalAppearance*>(&a)) {
    for (size_t i = 0; i < leaves; ++i) out[i] = g->EffectiveLobes(i);
  }
  return out;
}

SceneLight ToSceneLight(const EstimatedLight& e) {
  SceneLight l;
  l.type = e.type;
  l.position_m = e.position_m.cast<float>();
  l.direction = e.direction.cast<float>();
  return l;
}

}  // namespace

nlohmann::json GlobalFitReport::ToJson() const {
  nlohmann::json lj = nlohmann::json::array();
  for (const auto& l : lights) {
    nlohmann::json j = {{"type", l.type == LightType::kPoint ? "point" : "directional"},
                        {"rays", l.rays},
                        {"median_angle_deg", l.median_angle_deg}};
    if (l.type == LightType::kPoint) {
      j["position"] = {l.position_m.x(), l.position_m.y(), l.position_m.z()};
    } else {
      j["direction"] = {l.direction.x(), l.direction.y(), l.direction.z()};
    }
    lj.push_back(j);
  }
  nlohmann::json rj = nlohmann::json::array();
  for (const auto& r : refinements) {
    nlohmann::json j = {{"light", r.light},
                        {"materials", r.materials},
                        {"samples", r.samples},
                        {"cost_before", r.cost_before},
                        {"cost_after", r.cost_after}};
    if (r.result.type == LightType::kPoint) {
      j["position"] = {r.result.position_m.x(), r.result.position_m.y(), r.result.position_m.z()};
      j["radius_m"] = r.result.radius_m;
    } else {
      j["direction"] = {r.result.direction.x(), r.result.direction.y(), r.result.direction.z()};
      j["angular_radius_rad"] = r.result.angular_radius_rad;
    }
    rj.push_back(j);
  }
  return {{"seconds",
           {{"per_point_fit", per_point_s},
            {"normals", normals_s},
            {"lights", lights_s},
            {"materials", materials_s},
            {"visibility", visibility_s},
            {"material_fit", material_fit_s},
            {"light_refine", light_refine_s}}},
          {"rays", rays},
          {"normal_fallbacks", normal_fallbacks},
          {"lights", lj},
          {"materials", materials},
          {"specular_materials", specular_materials},
          {"leaves_with_global_lobes", leaves_with_global_lobes},
          {"refinements", rj},
          {"lights_dropped", lights_dropped}};
}

Result<Model> FitGlobalModel(const LightField& lf, const FitOptions& options,
                             const GlobalFitOptions& g, FitReport* report, GlobalFitReport* gr) {
  GlobalFitReport local;
  if (!gr) gr = &local;
  const Method method = options.method;
  if (method != Method::kGlobal && method != Method::kAuto) {
    return Status::Error("FitGlobalModel: method must be global or auto");
  }
  // Normals first: the per-point fit may build its quadtrees about them (--quadtree-axis normal).
  auto t0 = std::chrono::steady_clock::now();
  NormalOptions no = g.normals;
  no.threads = options.threads;
  // The light field's own neighbourhood normals, unless other options were asked for.
  const bool reuse = no.radius_cells == NormalOptions{}.radius_cells &&
                     no.min_leaves == NormalOptions{}.min_leaves &&
                     lf.neighbourhood_normals.normal.size() == lf.leaf_count();
  const LeafNormals normals = reuse ? lf.neighbourhood_normals : EstimateLeafNormals(lf, no);
  gr->normal_fallbacks = normals.fallbacks;
  gr->normals_s = Since(t0);

  t0 = std::chrono::steady_clock::now();
  FitOptions per_point = options;
  per_point.method = method == Method::kGlobal ? Method::kPhong : Method::kAuto;
  auto fitted = FitModel(lf, per_point, report, normals.normal);
  if (!fitted.ok()) return fitted.status();
  Model model = std::move(fitted.value());
  const size_t leaves = model.leaf_count();
  const std::vector<std::vector<PhongLobe>> lobes = PerLeafLobes(*model.appearance, leaves);
  gr->per_point_s = Since(t0);

  t0 = std::chrono::steady_clock::now();
  const std::vector<LightRay> rays = RaysFromLobes(model.position_m, normals.normal, lobes);
  Eigen::AlignedBox3d box;
  for (const auto& p : model.position_m) box.extend(p.cast<double>());
  LightEstimateOptions lo = g.lights;
  lo.max_lights = std::min(lo.max_lights, GlobalAppearance::kMaxLights);
  const LightEstimate estimate = EstimateLights(rays, box, lo);
  gr->rays = rays.size();
  gr->lights = estimate.lights;
  gr->lights_s = Since(t0);

  std::vector<SceneLight> lights;
  for (const auto& e : estimate.lights) lights.push_back(ToSceneLight(e));
  // No light: the per-point model stands (global keeps phong's lobes, in a global container).
  auto per_point_only = [&]() {
    auto a = std::make_unique<GlobalAppearance>(method, std::vector<SceneLight>{},
                                                std::vector<SceneMaterial>{}, true);
    for (size_t i = 0; i < leaves; ++i)
      a->AddLeaf(normals.normal[i], GlobalAppearance::kNoMaterial, 0, lobes[i]);
    model.method = method;
    model.appearance = std::move(a);
    model.appearance->AttachPositions(model.position_m);
    return std::move(model);
  };
  if (lights.empty()) return per_point_only();

  t0 = std::chrono::steady_clock::now();
  const MaterialClusters clusters = ClusterMaterials(lf.octree, model.background_rgb, g.materials);
  gr->materials = clusters.mean_rgb.size();
  gr->materials_s = Since(t0);

  // Materials that may be specular: enough of their leaves had a per-point lobe
  // (scene/material_fit.h). Only their leaves need shadow rays.
  std::vector<std::vector<size_t>> members(clusters.mean_rgb.size());
  for (size_t i = 0; i < leaves; ++i) {
    if (clusters.leaf_material[i] != kNoMaterialIndex)
      members[clusters.leaf_material[i]].push_back(i);
  }
  std::vector<bool> candidate(members.size(), false), wanted(leaves, false);
  for (size_t m = 0; m < members.size(); ++m) {
    size_t with_lobe = 0;
    for (size_t i : members[m]) with_lobe += !lobes[i].empty();
    candidate[m] = with_lobe >= g.material_fit.min_lobe_leaves;
    for (size_t i : members[m]) wanted[i] = candidate[m];
  }

  t0 = std::chrono::steady_clock::now();
  VisibilityOptions vo = g.visibility;
  vo.threads = options.threads;
  std::vector<uint8_t> visible =
      LightVisibility(lf.octree, model.position_m, normals.normal, lights, vo, wanted);
  gr->visibility_s = Since(t0);

  t0 = std::chrono::steady_clock::now();
  MaterialFitInput in{model.position_m, normals.normal, model.background_rgb,
                      visible,          lobes,          lights};
  std::vector<SceneMaterial> materials(members.size());
  ParallelFor(members.size(), options.threads, [&](size_t m) {
    if (!candidate[m]) {
      materials[m].diffuse_rgb = clusters.mean_rgb[m];
      materials[m].shape = g.material_fit.shape;
      return;
    }
    materials[m] = FitMaterial(lf, in, members[m], clusters.mean_rgb[m], g.material_fit).material;
  });
  gr->material_fit_s = Since(t0);

  // Light refinement, where a sharp material shows a light's disc: each light with every
  // specular material that sees it (scene/light_refine.h). Then shadows again (the lights
  // moved), and every other candidate material again with the refined lights.
  t0 = std::chrono::steady_clock::now();
  std::vector<bool> refined_material(members.size(), false);
  for (size_t k = 0; k < lights.size(); ++k) {
    std::vector<size_t> seeing;
    float sharpest = 0.0f;
    for (size_t m = 0; m < members.size(); ++m) {
      if (!materials[m].specular()) continue;
      if (std::any_of(members[m].begin(), members[m].end(),
                      [&](size_t i) { return (visible[i] >> k) & 1u; })) {
        seeing.push_back(m);
        sharpest = std::max(sharpest, materials[m].exponent);
      }
    }
    if (sharpest < g.light_refine.min_exponent) continue;
    std::vector<RefineMaterial> refine;
    for (size_t m : seeing) refine.push_back({members[m], materials[m]});
    LightRefineOptions ro = g.light_refine;
    ro.threads = options.threads;
    const LightRefineResult r = RefineLight(lf, in, k, refine, box, ro);
    if (!r.refined) continue;
    lights[k] = r.light;
    for (size_t j = 0; j < seeing.size(); ++j) {
      materials[seeing[j]] = r.materials[j];
      refined_material[seeing[j]] = true;
    }
    gr->refinements.push_back({k, seeing, r.samples, r.cost_before, r.cost_after, r.light});
  }
  if (!gr->refinements.empty()) {
    visible = LightVisibility(lf.octree, model.position_m, normals.normal, lights, vo, wanted);
    in.visible_lights = visible;
    ParallelFor(members.size(), options.threads, [&](size_t m) {
      if (candidate[m] && !refined_material[m]) {
        materials[m] =
            FitMaterial(lf, in, members[m], clusters.mean_rgb[m], g.material_fit).material;
      }
    });
  }
  gr->light_refine_s = Since(t0);

  // A light that no specular material sees explains no highlight: its rays were a chance
  // alignment of stray peaks (sharp_highlight at 128 px and 8 spp: four such lights from Cycles
  // noise, and not the real one). Drop it; with none left, the per-point model stands.
  std::vector<bool> used(lights.size(), false);
  for (size_t i = 0; i < leaves; ++i) {
    const uint16_t m = clusters.leaf_material[i];
    if (m == kNoMaterialIndex || !materials[m].specular()) continue;
    for (size_t k = 0; k < lights.size(); ++k) used[k] = used[k] || ((visible[i] >> k) & 1u);
  }
  std::vector<SceneLight> kept = KeepLights(lights, used, &visible);
  gr->lights_dropped = lights.size() - kept.size();
  if (kept.empty()) return per_point_only();
  lights = std::move(kept);
  for (const auto& m : materials) gr->specular_materials += m.specular();

  auto a = std::make_unique<GlobalAppearance>(method, lights, materials, method == Method::kAuto);
  for (size_t i = 0; i < leaves; ++i) {
    a->AddLeaf(normals.normal[i], clusters.leaf_material[i], visible[i], lobes[i]);
  }
  model.method = method;
  model.appearance = std::move(a);
  model.appearance->AttachPositions(model.position_m);
  const auto* ga = static_cast<const GlobalAppearance*>(model.appearance.get());
  for (size_t i = 0; i < leaves; ++i) gr->leaves_with_global_lobes += ga->UsesGlobalLobes(i);
  return model;
}

}  // namespace lumitree
