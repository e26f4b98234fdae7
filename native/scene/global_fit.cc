#include "scene/global_fit.h"

#include <algorithm>
#include <chrono>

#include "fit/leaf_fitter.h"
#include "scene/light_rays.h"
#include "util/parallel.h"
#include "util/seconds.h"

namespace lumitree {
namespace {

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

namespace {

// What the stages of FitGlobalModel hand on, in the order they fill it (README.md, "Methods").
struct GlobalFitState {
  Method method = Method::kGlobal;
  Model model;                                // the per-point model; then the global one
  LeafNormals normals;                        // per leaf, world frame
  std::vector<std::vector<PhongLobe>> lobes;  // per leaf, the per-point fit's lobes
  Eigen::AlignedBox3d box;                    // the leaves' bounds, metres
  std::vector<SceneLight> lights;
  MaterialClusters clusters;
  std::vector<std::vector<size_t>> members;  // leaves per material
  std::vector<bool> candidate;               // per material: may be specular
  std::vector<bool> wanted;                  // per leaf: needs shadow rays
  std::vector<uint8_t> visible;              // per leaf, a bit per light
  std::vector<SceneMaterial> materials;

  size_t leaves() const { return model.leaf_count(); }
  MaterialFitInput MaterialInput() const {
    return {model.position_m, normals.normal, model.background_rgb, visible, lobes, lights};
  }
};

// The light field's own neighbourhood normals, unless other options were asked for.
LeafNormals EstimateNormals(const LightField& lf, const FitOptions& options,
                            const GlobalFitOptions& g) {
  NormalOptions no = g.normals;
  no.threads = options.threads;
  const bool reuse = no.radius_cells == NormalOptions{}.radius_cells &&
                     no.min_leaves == NormalOptions{}.min_leaves &&
                     lf.neighbourhood_normals.normal.size() == lf.leaf_count();
  return reuse ? lf.neighbourhood_normals : EstimateLeafNormals(lf, no);
}

// Per-point lobes (phong for global, auto for auto), their quadtrees about the normals when
// --quadtree-axis normal asks for it.
Status FitPerPoint(const LightField& lf, const FitOptions& options, FitReport* report,
                   GlobalFitState* s) {
  const LeafFitterFactory per_point =
      s->method == Method::kGlobal ? MakePhongFitter : MakeAutoFitter;
  auto fitted = FitModel(lf, options, per_point, report, s->normals.normal);
  if (!fitted.ok()) return fitted.status();
  s->model = std::move(fitted.value());
  s->lobes.assign(s->leaves(), {});
  for (size_t i = 0; i < s->leaves(); ++i) s->lobes[i] = s->model.appearance->PerPointLobes(i);
  return Status::Ok();
}

// Lights from the rays that the per-point lobes reflect (scene/light_estimate.h).
void FindLights(const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr) {
  const std::vector<LightRay> rays =
      RaysFromLobes(s->model.position_m, s->normals.normal, s->lobes);
  for (const auto& p : s->model.position_m) s->box.extend(p.cast<double>());
  LightEstimateOptions lo = g.lights;
  lo.max_lights = std::min(lo.max_lights, GlobalAppearance::kMaxLights);
  const LightEstimate estimate = EstimateLights(rays, s->box, lo);
  gr->rays = rays.size();
  gr->lights = estimate.lights;
  for (const auto& e : estimate.lights) s->lights.push_back(ToSceneLight(e));
}

// Materials by diffuse colour; those where enough leaves had a per-point lobe may be specular
// (scene/material_fit.h), and only their leaves need shadow rays.
void GroupMaterials(const LightField& lf, const GlobalFitOptions& g, GlobalFitState* s) {
  s->clusters = ClusterMaterials(lf.octree, s->model.background_rgb, g.materials);
  s->members.assign(s->clusters.mean_rgb.size(), {});
  for (size_t i = 0; i < s->leaves(); ++i) {
    if (s->clusters.leaf_material[i] != kNoMaterialIndex)
      s->members[s->clusters.leaf_material[i]].push_back(i);
  }
  s->candidate.assign(s->members.size(), false);
  s->wanted.assign(s->leaves(), false);
  for (size_t m = 0; m < s->members.size(); ++m) {
    size_t with_lobe = 0;
    for (size_t i : s->members[m]) with_lobe += !s->lobes[i].empty();
    s->candidate[m] = with_lobe >= g.material_fit.min_lobe_leaves;
    for (size_t i : s->members[m]) s->wanted[i] = s->candidate[m];
  }
}

void TraceShadows(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s) {
  VisibilityOptions vo = g.visibility;
  vo.threads = options.threads;
  s->visible =
      LightVisibility(lf.octree, s->model.position_m, s->normals.normal, s->lights, vo, s->wanted);
}

// Fits every candidate material for which `refit(m)` holds; a material that cannot be specular
// keeps its mean diffuse colour.
template <typename Refit>
void FitMaterials(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s, Refit refit) {
  const MaterialFitInput in = s->MaterialInput();
  ParallelFor(s->members.size(), options.threads, [&](size_t m) {
    if (!refit(m)) return;
    if (!s->candidate[m]) {
      s->materials[m].diffuse_rgb = s->clusters.mean_rgb[m];
      s->materials[m].shape = g.material_fit.shape;
      return;
    }
    s->materials[m] =
        FitMaterial(lf, in, s->members[m], s->clusters.mean_rgb[m], g.material_fit).material;
  });
}

// Refines light k with every specular material that sees it, where the sharpest of them could
// show its disc (scene/light_refine.h); marks the materials it refitted.
void RefineOneLight(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                    size_t k, GlobalFitState* s, std::vector<bool>* refined, GlobalFitReport* gr) {
  std::vector<size_t> seeing;
  float sharpest = 0.0f;
  for (size_t m = 0; m < s->members.size(); ++m) {
    if (!s->materials[m].specular()) continue;
    if (std::any_of(s->members[m].begin(), s->members[m].end(),
                    [&](size_t i) { return (s->visible[i] >> k) & 1u; })) {
      seeing.push_back(m);
      sharpest = std::max(sharpest, s->materials[m].exponent);
    }
  }
  if (sharpest < g.light_refine.min_exponent) return;
  std::vector<RefineMaterial> refine;
  for (size_t m : seeing) refine.push_back({s->members[m], s->materials[m]});
  LightRefineOptions ro = g.light_refine;
  ro.solver.threads = options.threads;
  const LightRefineResult r = RefineLight(lf, s->MaterialInput(), k, refine, s->box, ro);
  if (!r.refined) return;
  s->lights[k] = r.light;
  for (size_t j = 0; j < seeing.size(); ++j) {
    s->materials[seeing[j]] = r.materials[j];
    (*refined)[seeing[j]] = true;
  }
  gr->refinements.push_back({k, seeing, r.samples, r.cost_before, r.cost_after, r.light});
}

// Each light in turn; then shadows again (the lights moved), and every other candidate material
// again with the refined lights.
void RefineLights(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s, GlobalFitReport* gr) {
  std::vector<bool> refined(s->members.size(), false);
  for (size_t k = 0; k < s->lights.size(); ++k) RefineOneLight(lf, options, g, k, s, &refined, gr);
  if (gr->refinements.empty()) return;
  TraceShadows(lf, options, g, s);
  FitMaterials(lf, options, g, s, [&](size_t m) { return s->candidate[m] && !refined[m]; });
}

// A light that no specular material sees explains no highlight: its rays were a chance
// alignment of stray peaks (Cycles noise). Drops it, and its bit from every leaf.
void DropUnseenLights(GlobalFitState* s, GlobalFitReport* gr) {
  std::vector<bool> used(s->lights.size(), false);
  for (size_t i = 0; i < s->leaves(); ++i) {
    const uint16_t m = s->clusters.leaf_material[i];
    if (m == kNoMaterialIndex || !s->materials[m].specular()) continue;
    for (size_t k = 0; k < s->lights.size(); ++k) used[k] = used[k] || ((s->visible[i] >> k) & 1u);
  }
  std::vector<SceneLight> kept = KeepLights(s->lights, used, &s->visible);
  gr->lights_dropped = s->lights.size() - kept.size();
  s->lights = std::move(kept);
}

// No light: the per-point model stands (global keeps phong's lobes, in a global container).
Model PerPointOnly(GlobalFitState* s) {
  auto a = std::make_unique<GlobalAppearance>(s->method, std::vector<SceneLight>{},
                                              std::vector<SceneMaterial>{}, true);
  for (size_t i = 0; i < s->leaves(); ++i)
    a->AddLeaf(s->normals.normal[i], GlobalAppearance::kNoMaterial, 0, s->lobes[i]);
  s->model.method = s->method;
  s->model.appearance = std::move(a);
  s->model.appearance->AttachPositions(s->model.position_m);
  return std::move(s->model);
}

Model AssembleGlobalModel(GlobalFitState* s, GlobalFitReport* gr) {
  for (const auto& m : s->materials) gr->specular_materials += m.specular();
  auto a = std::make_unique<GlobalAppearance>(s->method, s->lights, s->materials,
                                              s->method == Method::kAuto);
  for (size_t i = 0; i < s->leaves(); ++i) {
    a->AddLeaf(s->normals.normal[i], s->clusters.leaf_material[i], s->visible[i], s->lobes[i]);
    gr->leaves_with_global_lobes += a->UsesGlobalLobes(i);
  }
  s->model.method = s->method;
  s->model.appearance = std::move(a);
  s->model.appearance->AttachPositions(s->model.position_m);
  return std::move(s->model);
}

}  // namespace

Result<Model> FitGlobalModel(const LightField& lf, const FitOptions& options,
                             const GlobalFitOptions& g, FitReport* report, GlobalFitReport* gr) {
  GlobalFitReport local;
  if (!gr) gr = &local;
  if (options.method != Method::kGlobal && options.method != Method::kAuto) {
    return Status::Error("FitGlobalModel: method must be global or auto");
  }
  using Clock = std::chrono::steady_clock;
  GlobalFitState s;
  s.method = options.method;
  // Normals first: the per-point fit may build its quadtrees about them.
  auto t0 = Clock::now();
  s.normals = EstimateNormals(lf, options, g);
  gr->normal_fallbacks = s.normals.fallbacks;
  gr->normals_s = SecondsSince(t0);
  t0 = Clock::now();
  if (Status st = FitPerPoint(lf, options, report, &s); !st.ok()) return st;
  gr->per_point_s = SecondsSince(t0);
  t0 = Clock::now();
  FindLights(g, &s, gr);
  gr->lights_s = SecondsSince(t0);
  if (s.lights.empty()) return PerPointOnly(&s);
  t0 = Clock::now();
  GroupMaterials(lf, g, &s);
  gr->materials = s.clusters.mean_rgb.size();
  gr->materials_s = SecondsSince(t0);
  t0 = Clock::now();
  TraceShadows(lf, options, g, &s);
  gr->visibility_s = SecondsSince(t0);
  t0 = Clock::now();
  s.materials.assign(s.members.size(), SceneMaterial{});
  FitMaterials(lf, options, g, &s, [](size_t) { return true; });
  gr->material_fit_s = SecondsSince(t0);
  t0 = Clock::now();
  RefineLights(lf, options, g, &s, gr);
  gr->light_refine_s = SecondsSince(t0);
  DropUnseenLights(&s, gr);
  return s.lights.empty() ? PerPointOnly(&s) : AssembleGlobalModel(&s, gr);
}

}  // namespace lumitree
