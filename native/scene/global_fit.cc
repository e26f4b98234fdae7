#include "scene/global_fit.h"

#include <chrono>

#include "fit/leaf_fitter.h"
#include "scene/global_fit_stages.h"
#include "util/seconds.h"

namespace lumitree {

namespace {

nlohmann::json HeldOutJson(const std::vector<GlobalFitReport::HeldOut>& held_out) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& h : held_out)
    j.push_back({{"light", h.light}, {"samples", h.samples}, {"gain", h.gain}});
  return j;
}

nlohmann::json LobeChoicesJson(const std::vector<LobeChoice>& choices) {
  nlohmann::json j = nlohmann::json::array();
  for (size_t m = 0; m < choices.size(); ++m) {
    const LobeChoice& c = choices[m];
    j.push_back({{"material", m + 1 == choices.size() ? nlohmann::json() : nlohmann::json(m)},
                 {"leaves", c.leaves},
                 {"samples", c.samples},
                 {"cost_none", c.cost_none},
                 {"cost_per_point", c.cost_per_point},
                 {"cost_scene", c.scene_specular ? nlohmann::json(c.cost_scene) : nlohmann::json()},
                 {"chosen", LobeSourceName(c.chosen)}});
  }
  return j;
}

// For auto, each material keeps the lobes its held-out samples call for (with no light, the
// materials are grouped for that alone); where declared, each specular material's reflected
// environment; then the model, with the scene's lobes or without.
Result<Model> Finish(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                     GlobalFitState* s, GlobalFitReport* gr) {
  if (s->method == Method::kAuto) {
    const auto t0 = std::chrono::steady_clock::now();
    if (s->clusters.leaf_material.empty()) {
      GroupMaterials(lf, g, s);
      s->materials.assign(s->members.size(), SceneMaterial{});
      gr->materials = s->members.size();
    }
    if (Status st = ChooseLobeSources(lf, options, g, s, gr); !st.ok()) return st;
    DropUnseenLights(s, gr);
    gr->lobe_choice_s = SecondsSince(t0);
  }
  if (g.fit_environment && !s->lights.empty()) {
    const auto t0 = std::chrono::steady_clock::now();
    if (Status st = FitEnvironmentTerms(lf, options, g, s, gr); !st.ok()) return st;
    gr->environment_s = SecondsSince(t0);
  }
  if (!s->lights.empty()) return AssembleGlobalModel(s, gr);
  s->lights = s->shading_lights;
  s->visible.assign(s->leaves(), 0);
  return PerPointOnly(s);
}

nlohmann::json EnvironmentsJson(const std::vector<MaterialEnvironment>& environments) {
  nlohmann::json j = nlohmann::json::array();
  for (size_t m = 0; m < environments.size(); ++m) {
    const MaterialEnvironment& e = environments[m];
    if (e.samples == 0) continue;
    j.push_back({{"material", m},
                 {"samples", e.samples},
                 {"held_out_samples", e.held_out_samples},
                 {"held_out_before", e.held_out_before},
                 {"held_out_after", e.held_out_after},
                 {"kept", e.kept}});
  }
  return j;
}

// A light's position (point, area, spot), an area light's normal, a spot's axis and cone, or the
// direction towards a directional light: a SceneLight or an EstimatedLight.
template <typename Light>
void AddWhere(const Light& l, nlohmann::json* j) {
  if (l.type != LightType::kDirectional)
    (*j)["position"] = {l.position_m.x(), l.position_m.y(), l.position_m.z()};
  if (l.type == LightType::kArea)
    (*j)["normal"] = {l.direction.x(), l.direction.y(), l.direction.z()};
  if (l.type == LightType::kDirectional || l.type == LightType::kSpot)
    (*j)["direction"] = {l.direction.x(), l.direction.y(), l.direction.z()};
}

// A scene light's place, and a spot's cone in Blender's terms (the whole angle, the blend).
void AddWhere(const SceneLight& l, nlohmann::json* j) {
  AddWhere<SceneLight>(l, j);
  if (l.type != LightType::kSpot) return;
  (*j)["spot_angle_rad"] = 2.0 * std::acos(static_cast<double>(l.spot_cos_half_angle));
  (*j)["spot_blend"] = l.spot_blend;
}

nlohmann::json ShadingSearchJson(const GlobalFitReport& gr) {
  if (!gr.shading_searched) return nullptr;
  nlohmann::json steps = nlohmann::json::array();
  for (const ShadingSearchStep& st : gr.shading_search) {
    const SceneLight& l = st.light;
    nlohmann::json j = {{"held_out_before", st.held_out_before},
                        {"held_out_after", st.held_out_after},
                        {"gain", st.Gain()},
                        {"kept", st.kept}};
    AddWhere(l, &j);
    steps.push_back(j);
  }
  return {{"steps", steps}, {"scene_terms_tried", gr.shading_lights_tried}};
}

nlohmann::json PenumbraeJson(const std::vector<PenumbraSize>& penumbrae) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t k = 0; k < penumbrae.size(); ++k) {
    const PenumbraSize& p = penumbrae[k];
    nlohmann::json entry = {{"light", k},
                            {"measured", p.measured},
                            {"radius_m", p.radius_m},
                            {"cost_point", p.cost_point},
                            {"cost_sized", p.cost_sized},
                            {"penumbra_leaves", p.penumbra_leaves}};
    const PenumbraRectangle& r = p.rectangle;
    if (r.tried) {
      entry["rectangle"] = {{"measured", r.measured},
                            {"size_m", {r.long_m, r.short_m}},
                            {"long_axis", {r.long_axis.x(), r.long_axis.y(), r.long_axis.z()}},
                            {"cost", r.cost},
                            {"cost_square", r.cost_square}};
    }
    out.push_back(std::move(entry));
  }
  return out;
}

nlohmann::json ShadingJson(const GlobalFitReport::Shading& s) {
  nlohmann::json lights = nlohmann::json::array();
  for (const SceneLight& l : s.result) {
    if (!l.has_position()) continue;
    nlohmann::json j = {{"type", LightTypeName(l.type)}};
    AddWhere(l, &j);
    lights.push_back(j);
  }
  return {{"fitted", s.fitted},
          {"judged", s.judged},
          {"kept", s.kept},
          {"leaves", s.leaves},
          {"cost_before", s.cost_before},
          {"cost_after", s.cost_after},
          {"cost_as_points", s.cost_as_points},
          {"held_out_before", s.held_out_before},
          {"held_out_after", s.held_out_after},
          {"located_lights", lights},
          {"penumbrae", PenumbraeJson(s.penumbrae)},
          {"sizes_kept", s.sizes_kept},
          {"sized_held_out_before", s.sized_held_out_before},
          {"sized_held_out_after", s.sized_held_out_after}};
}

}  // namespace

nlohmann::json JoinsJson(const std::vector<GlobalFitReport::Join>& joins) {
  nlohmann::json out = nlohmann::json::array();
  for (const GlobalFitReport::Join& j : joins)
    out.push_back({{"materials", j.materials},
                   {"held_out_parts", j.held_out_parts},
                   {"held_out_joined", j.held_out_joined},
                   {"kept", j.kept}});
  return out;
}

nlohmann::json GlobalFitReport::ToJson() const {
  nlohmann::json lj = nlohmann::json::array();
  for (const auto& l : lights) {
    nlohmann::json j = {{"type", LightTypeName(l.type)},
                        {"rays", l.rays},
                        {"median_angle_deg", l.median_angle_deg}};
    AddWhere(l, &j);
    lj.push_back(j);
  }
  nlohmann::json rj = nlohmann::json::array();
  for (const auto& r : refinements) {
    nlohmann::json j = {{"light", r.light},
                        {"materials", r.materials},
                        {"samples", r.samples},
                        {"cost_before", r.cost_before},
                        {"cost_after", r.cost_after},
                        {"held_out_before", r.held_out_before},
                        {"held_out_after", r.held_out_after},
                        {"kept", r.kept}};
    AddWhere(r.result, &j);
    if (r.result.has_position()) {
      j["radius_m"] = r.result.radius_m;
    } else {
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
            {"light_refine", light_refine_s},
            {"lobe_choice", lobe_choice_s},
            {"shading_lights", shading_s},
            {"shading_penumbrae", shading.penumbrae_s},
            {"shading_search", shading_search_s},
            {"environment", environment_s}}},
          {"rays", rays},
          {"normal_fallbacks", normal_fallbacks},
          {"lights", lj},
          {"materials", materials},
          {"specular_materials", specular_materials},
          {"leaves_with_global_lobes", leaves_with_global_lobes},
          {"refinements", rj},
          {"shading", ShadingJson(shading)},
          {"shading_search", ShadingSearchJson(*this)},
          {"material_joins", JoinsJson(joins)},
          {"lights_dropped", lights_dropped},
          {"lights_unearned", lights_unearned},
          {"lights_retried", lights_retried},
          {"held_out", HeldOutJson(held_out)},
          {"lobe_choices", LobeChoicesJson(lobe_choices)},
          {"environments", EnvironmentsJson(environments)}};
}

namespace {

// The stages from the lights found to the last drop: materials, shadows, the material fit, the
// lights' refinements, and the lights that do not earn their place or that no specular material
// sees.
Status FitSceneTerms(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                     GlobalFitState* s, GlobalFitReport* gr) {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  GroupMaterials(lf, g, s);
  // From here on the stages read only the samples of the candidate materials' leaves.
  if (Status st = lf.HoldResident(s->wanted, g.max_resident_samples); !st.ok()) return st;
  gr->materials = s->clusters.mean_rgb.size();
  gr->materials_s += SecondsSince(t0);
  t0 = Clock::now();
  TraceShadows(lf, options, g, s);
  gr->visibility_s += SecondsSince(t0);
  t0 = Clock::now();
  s->materials.assign(s->members.size(), SceneMaterial{});
  s->shape.clear();
  FitMaterials(lf, options, g, s, [](size_t) { return true; });
  JoinMaterialsByLobes(lf, options, g, s, gr);
  gr->materials = s->clusters.mean_rgb.size();
  gr->material_fit_s += SecondsSince(t0);
  t0 = Clock::now();
  RefineLights(lf, options, g, s, gr);
  const auto t_shading = Clock::now();
  RefineLightsByShading(lf, options, g, s, gr);
  gr->shading_s += SecondsSince(t_shading);
  DropUnearnedLights(lf, options, g, s, gr);
  gr->light_refine_s += SecondsSince(t0);
  DropUnseenLights(s, gr);
  return Status::Ok();
}

// What FitSceneTerms reported of an earlier try: a second try reports itself alone.
void ForgetSceneTermsReport(GlobalFitReport* gr) {
  gr->refinements.clear();
  gr->held_out.clear();
  gr->shading = {};
  gr->joins.clear();
  gr->lights_dropped = gr->lights_unearned = 0;
}

// global's lights come from the rays of its per-point Phong lobes. Where none of them earned its
// place, the rays of the lobes BIC keeps (auto's per-point fit) are tried once more: a lobe that a
// leaf's noise explains as well reflects a ray to nowhere, and a few such precise rays can outvote
// the true light's (native/README.md, "Stages"). The Phong lobes stay the per-point model.
Status RetryWithBicRays(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                        const std::vector<Eigen::Vector3f>& background_rgb, GlobalFitState* s,
                        GlobalFitReport* gr) {
  auto bic = FitModel(lf, options, MakeAutoFitter, nullptr, s->normals.normal);
  if (!bic.ok()) return bic.status();
  std::vector<std::vector<PhongLobe>> lobes(s->leaves());
  for (size_t i = 0; i < s->leaves(); ++i) lobes[i] = bic.value().appearance->PerPointLobes(i);
  // The scene terms start again from the per-point fit's backgrounds, as the first try did.
  s->model.background_rgb = background_rgb;
  gr->lights_retried = gr->lights.size();
  ForgetSceneTermsReport(gr);
  FindLightsFrom(g, lobes, s, gr);
  if (s->lights.empty()) return Status::Ok();
  return FitSceneTerms(lf, options, g, s, gr);
}

// What the scene terms change of the state, for a try that may be taken back.
struct SceneTermsSnapshot {
  std::vector<Eigen::Vector3f> background_rgb;
  MaterialClusters clusters;
  std::vector<std::vector<size_t>> members;
  std::vector<bool> candidate, wanted;
  std::vector<uint8_t> visible;
  std::vector<SceneMaterial> materials;
  std::vector<LobeShape> shape;
  NormalGradients normal_gradients;

  explicit SceneTermsSnapshot(const GlobalFitState& s)
      : background_rgb(s.model.background_rgb),
        clusters(s.clusters),
        members(s.members),
        candidate(s.candidate),
        wanted(s.wanted),
        visible(s.visible),
        materials(s.materials),
        shape(s.shape),
        normal_gradients(s.normal_gradients) {}
  void RestoreTo(GlobalFitState* s) const {
    s->model.background_rgb = background_rgb;
    s->clusters = clusters;
    s->members = members;
    s->candidate = candidate;
    s->wanted = wanted;
    s->visible = visible;
    s->materials = materials;
    s->shape = shape;
    s->normal_gradients = normal_gradients;
  }
};

// No highlight left a light: the diffuse shading is searched for lights, and the scene terms are
// fitted with them, so that a material whose highlights were too few or too sharp to place a
// light may still show one (native/README.md, "Stages"). Where no material becomes specular,
// the state is as it was, and the lights stay only as the model's record of the scene.
Status TryLightsFromShading(const LightField& lf, const FitOptions& options,
                            const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr) {
  const SceneTermsSnapshot before(*s);
  const auto t0 = std::chrono::steady_clock::now();
  FindLightsInShadingStage(lf, options, g, s, gr);
  gr->shading_search_s = SecondsSince(t0);
  s->shading_lights = s->lights;
  // The scene terms group the per-point fit's own backgrounds, as the highlights' lights do.
  before.RestoreTo(s);
  if (s->lights.empty()) return Status::Ok();
  gr->shading_lights_tried = true;
  // The report describes this try, as it does the BIC rays' (RetryWithBicRays).
  ForgetSceneTermsReport(gr);
  if (Status st = FitSceneTerms(lf, options, g, s, gr); !st.ok()) return st;
  if (s->lights.empty()) before.RestoreTo(s);
  return Status::Ok();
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
  // Only global may try again (RetryWithBicRays), from these backgrounds.
  const std::vector<Eigen::Vector3f> background_rgb =
      s.method == Method::kGlobal && !s.lights.empty() ? s.model.background_rgb
                                                       : std::vector<Eigen::Vector3f>{};
  if (!s.lights.empty()) {
    if (Status st = FitSceneTerms(lf, options, g, &s, gr); !st.ok()) return st;
  }
  if (s.method == Method::kGlobal && s.lights.empty() && !gr->lights.empty()) {
    if (Status st = RetryWithBicRays(lf, options, g, background_rgb, &s, gr); !st.ok()) return st;
  }
  if (s.lights.empty()) {
    if (Status st = TryLightsFromShading(lf, options, g, &s, gr); !st.ok()) return st;
  }
  return Finish(lf, options, g, &s, gr);
}

}  // namespace lumitree
