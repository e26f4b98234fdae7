#include "scene/global_fit_stages.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <numeric>

#include "fit/leaf_fitter.h"
#include "scene/area_light_try.h"
#include "scene/light_rays.h"
#include "scene/light_worth.h"
#include "scene/penumbra_size.h"
#include "scene/shadow_rays.h"
#include "scene/spot_light_try.h"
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

LeafNormals EstimateNormals(const LightField& lf, const FitOptions& options,
                            const GlobalFitOptions& g) {
  NormalOptions no = g.normals;
  no.threads = options.threads;
  const bool reuse = no.radius_cells == NormalOptions{}.radius_cells &&
                     no.min_leaves == NormalOptions{}.min_leaves &&
                     lf.neighbourhood_normals.normal.size() == lf.leaf_count();
  return reuse ? lf.neighbourhood_normals : EstimateLeafNormals(lf, no);
}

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

void FindLights(const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr) {
  FindLightsFrom(g, s->lobes, s, gr);
}

void FindLightsFrom(const GlobalFitOptions& g, std::span<const std::vector<PhongLobe>> lobes,
                    GlobalFitState* s, GlobalFitReport* gr) {
  const std::vector<LightRay> rays = RaysFromLobes(s->model.position_m, s->normals.normal, lobes);
  s->box = Eigen::AlignedBox3d();
  for (const auto& p : s->model.position_m) s->box.extend(p.cast<double>());
  LightEstimateOptions lo = g.lights;
  lo.max_lights = std::min(lo.max_lights, GlobalAppearance::kMaxLights);
  const LightEstimate estimate = EstimateLights(rays, s->box, lo);
  gr->rays = rays.size();
  gr->lights = estimate.lights;
  s->lights.clear();
  for (const auto& e : estimate.lights) s->lights.push_back(ToSceneLight(e));
}

namespace {

// A leaf in no material that is brighter than the leaves of a candidate material about it saw
// that material's highlight: a highlight, or a silhouette pixel's mix with what lay behind, made
// its background too bright and too white to join its surface by colour. Most such leaves hold
// one or two samples. It joins the material its neighbours share (at least
// kMinAdoptingNeighbours of them, one cell about it), and takes their median background, so that
// the material's lobes, not a background, explain what it saw.
constexpr int kMinAdoptingNeighbours = 3;

void AdoptHighlightLeaves(const LightField& lf, GlobalFitState* s) {
  std::vector<std::pair<size_t, uint16_t>> adopted;
  std::vector<Eigen::Vector3f> adopted_rgb;
  for (size_t i = 0; i < s->leaves(); ++i) {
    if (s->clusters.leaf_material[i] != kNoMaterialIndex) continue;
    std::vector<std::pair<uint16_t, size_t>> around;  // (material, leaf)
    lf.octree.ForEachNeighbour(i, 1, [&](size_t j, const Eigen::Vector3i&) {
      const uint16_t m = s->clusters.leaf_material[j];
      if (j != i && m != kNoMaterialIndex && s->candidate[m]) around.emplace_back(m, j);
    });
    if (around.size() < static_cast<size_t>(kMinAdoptingNeighbours)) continue;
    // The most common material about it; ties to the lower index.
    std::sort(around.begin(), around.end());
    uint16_t best = around[0].first;
    size_t best_count = 0;
    for (size_t a = 0; a < around.size();) {
      size_t b = a;
      while (b < around.size() && around[b].first == around[a].first) ++b;
      if (b - a > best_count) {
        best = around[a].first;
        best_count = b - a;
      }
      a = b;
    }
    if (best_count < static_cast<size_t>(kMinAdoptingNeighbours)) continue;
    std::array<std::vector<float>, 3> channel;
    for (const auto& [m, j] : around) {
      if (m != best) continue;
      for (int c = 0; c < 3; ++c) channel[c].push_back(s->model.background_rgb[j][c]);
    }
    Eigen::Vector3f median;
    for (int c = 0; c < 3; ++c) {
      auto mid = channel[c].begin() + channel[c].size() / 2;
      std::nth_element(channel[c].begin(), mid, channel[c].end());
      median[c] = *mid;
    }
    if (!(s->model.background_rgb[i].sum() > median.sum())) continue;
    adopted.emplace_back(i, best);
    adopted_rgb.push_back(median);
  }
  // Applied after the scan, so that no leaf's adoption depends on another's.
  for (size_t k = 0; k < adopted.size(); ++k) {
    const auto [i, m] = adopted[k];
    s->clusters.leaf_material[i] = m;
    s->members[m].push_back(i);
    ++s->clusters.leaves[m];
    s->wanted[i] = true;
    s->model.background_rgb[i] = adopted_rgb[k];
  }
  for (auto& members : s->members) std::sort(members.begin(), members.end());
}

// The candidates' leaves, each from its own material's neighbours, as the global model will
// turn them when it renders.
void GroupNormalGradients(GlobalFitState* s) {
  std::vector<uint16_t> group(s->leaves(), NormalGradients::kNoGroup);
  for (size_t i = 0; i < s->leaves(); ++i) {
    if (s->wanted[i]) group[i] = s->clusters.leaf_material[i];
  }
  s->normal_gradients =
      NormalGradients(s->model.position_m, s->normals.normal, group, s->model.voxel_m);
}

}  // namespace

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
  AdoptHighlightLeaves(lf, s);
  GroupNormalGradients(s);
}

void TraceShadows(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s) {
  VisibilityOptions vo = g.visibility;
  vo.threads = options.threads;
  s->visible =
      LightVisibility(lf.octree, s->model.position_m, s->normals.normal, s->lights, vo, s->wanted);
}

namespace {

// The candidates' first fit: each pair of a material and a shape the options allow is one task,
// the largest materials' first, so that the shapes of one material fit on different cores;
// then each material keeps the shape whose held-out samples' squared residuals are least
// (MaterialHeldOutSquares; ties: the earlier shape, the options' own first).
void FitChoosingShapes(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                       const MaterialFitInput& in, std::span<const size_t> order,
                       const std::function<bool(size_t)>& refit, GlobalFitState* s) {
  const MaterialFitOptions& o = g.material_fit;
  std::vector<LobeShape> shapes = {o.shape};
  for (const LobeShape shape : o.alternatives) {
    if (std::find(shapes.begin(), shapes.end(), shape) == shapes.end()) shapes.push_back(shape);
  }
  std::vector<size_t> materials;
  for (const size_t m : order) {
    if (refit(m) && s->candidate[m]) materials.push_back(m);
  }
  const size_t n = shapes.size();
  std::vector<SceneMaterial> fitted(materials.size() * n);
  std::vector<double> held_out_cost(fitted.size(), 0.0);
  ParallelFor(fitted.size(), options.threads, [&](size_t t) {
    const size_t m = materials[t / n];
    MaterialFitOptions shaped = o;
    shaped.shape = shapes[t % n];
    fitted[t] = FitMaterial(lf, in, s->members[m], s->clusters.mean_rgb[m], shaped).material;
    if (n > 1)
      held_out_cost[t] = MaterialHeldOutSquares(lf, in, s->members[m], fitted[t], o.clip_level);
  });
  for (size_t k = 0; k < materials.size(); ++k) {
    size_t best = k * n;
    for (size_t t = best + 1; t < (k + 1) * n; ++t) {
      if (held_out_cost[t] < held_out_cost[best]) best = t;
    }
    s->materials[materials[k]] = fitted[best];
    s->shape[materials[k]] = fitted[best].shape;
  }
}

}  // namespace

void FitMaterials(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s, const std::function<bool(size_t)>& refit) {
  const MaterialFitInput in = s->MaterialInput();
  const bool choose = s->shape.size() != s->members.size();
  if (choose) s->shape.assign(s->members.size(), g.material_fit.shape);
  // Largest first: each material's fit is one task, and its time grows with its leaves, so the
  // largest one started last would leave the other cores idle while it runs.
  std::vector<size_t> order(s->members.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return s->members[a].size() > s->members[b].size(); });
  ParallelFor(order.size(), options.threads, [&](size_t k) {
    const size_t m = order[k];
    if (!refit(m)) return;
    if (!s->candidate[m]) {
      s->materials[m].diffuse_rgb = s->clusters.mean_rgb[m];
      s->materials[m].shape = s->shape[m];
      return;
    }
    if (choose) return;  // below, a task for each shape
    MaterialFitOptions o = g.material_fit;
    o.shape = s->shape[m];
    s->materials[m] = FitMaterial(lf, in, s->members[m], s->clusters.mean_rgb[m], o).material;
  });
  if (choose) FitChoosingShapes(lf, options, g, in, order, refit, s);
}

namespace {

// One group of MaterialsToJoin fitted as one material over all its leaves, against its parts on
// the held-out views.
struct JoinTry {
  std::vector<size_t> leaves;  // the parts' leaves, in order
  Eigen::Vector3f mean_rgb = Eigen::Vector3f::Zero();
  SceneMaterial joined;
  GlobalFitReport::Join report;
};

JoinTry TryJoin(const LightField& lf, const GlobalFitOptions& g, const GlobalFitState& s,
                const MaterialFitInput& in, const std::vector<size_t>& group) {
  JoinTry t;
  t.report.materials = group;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t m : group) {
    t.leaves.insert(t.leaves.end(), s.members[m].begin(), s.members[m].end());
    sum += s.clusters.mean_rgb[m].cast<double>() * double(s.members[m].size());
    t.report.held_out_parts +=
        MaterialHeldOutCost(lf, in, s.members[m], s.materials[m], g.material_fit.clip_level);
  }
  std::sort(t.leaves.begin(), t.leaves.end());
  t.mean_rgb = (sum / double(t.leaves.size())).cast<float>();
  MaterialFitOptions o = g.material_fit;
  o.shape = s.shape[group.front()];
  t.joined = FitMaterial(lf, in, t.leaves, t.mean_rgb, o).material;
  t.report.held_out_joined =
      MaterialHeldOutCost(lf, in, t.leaves, t.joined, g.material_fit.clip_level);
  t.report.kept = t.joined.specular() &&
                  t.report.held_out_joined <=
                      (1.0 + g.material_join.max_held_out_rise) * t.report.held_out_parts;
  return t;
}

// The kept joins applied: every material numbered again in order, a joined one in its first
// part's place with the lobe it was judged by. Returns how many were joined.
size_t ApplyJoins(const std::vector<JoinTry>& tries, GlobalFitState* s) {
  const size_t n = s->members.size();
  std::vector<size_t> into(n);  // the material each old one joins (itself if none)
  std::iota(into.begin(), into.end(), size_t{0});
  std::vector<const JoinTry*> joined_at(n, nullptr);
  for (const JoinTry& t : tries) {
    if (!t.report.kept) continue;
    for (size_t m : t.report.materials) into[m] = t.report.materials.front();
    joined_at[t.report.materials.front()] = &t;
  }
  std::vector<size_t> index(n, 0);
  size_t joined = 0;
  std::vector<std::vector<size_t>> members;
  std::vector<Eigen::Vector3f> mean_rgb;
  std::vector<size_t> leaves;
  std::vector<bool> candidate;
  std::vector<LobeShape> shape;
  std::vector<SceneMaterial> materials;
  for (size_t m = 0; m < n; ++m) {
    if (into[m] != m) continue;
    index[m] = members.size();
    const JoinTry* t = joined_at[m];
    joined += t != nullptr;
    members.push_back(t ? t->leaves : s->members[m]);
    mean_rgb.push_back(t ? t->mean_rgb : s->clusters.mean_rgb[m]);
    leaves.push_back(members.back().size());
    candidate.push_back(s->candidate[m]);
    shape.push_back(s->shape[m]);
    materials.push_back(t ? t->joined : s->materials[m]);
  }
  for (uint16_t& m : s->clusters.leaf_material) {
    if (m != kNoMaterialIndex) m = static_cast<uint16_t>(index[into[m]]);
  }
  s->clusters.mean_rgb = std::move(mean_rgb);
  s->clusters.leaves = std::move(leaves);
  s->members = std::move(members);
  s->candidate = std::move(candidate);
  s->shape = std::move(shape);
  s->materials = std::move(materials);
  return joined;
}

}  // namespace

void JoinMaterialsByLobes(const LightField& lf, const FitOptions& options,
                          const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr) {
  const std::vector<std::vector<size_t>> groups =
      MaterialsToJoin(lf.octree, s->clusters.leaf_material, s->materials, g.material_join);
  if (groups.empty()) return;
  const MaterialFitInput in = s->MaterialInput();
  std::vector<JoinTry> tries(groups.size());
  ParallelFor(groups.size(), options.threads,
              [&](size_t k) { tries[k] = TryJoin(lf, g, *s, in, groups[k]); });
  for (const JoinTry& t : tries) gr->joins.push_back(t.report);
  if (ApplyJoins(tries, s) > 0) GroupNormalGradients(s);
}

namespace {

// Whether a refinement of light k (to `lights` and `materials`) predicts the held-out views'
// samples of the specular leaves that see it better than the scene as it stands; into `report`.
// Where the lobes' shape does not match the surface's, the samples can pull a light off its
// place, and these views, which the refinement did not see, say so.
void JudgeOnHeldOutViews(const LightField& lf, const GlobalFitOptions& g, size_t k,
                         const GlobalFitState& s, const std::vector<SceneLight>& lights,
                         const std::vector<SceneMaterial>& materials,
                         GlobalFitReport::Refinement* report) {
  const MaterialFitInput in = s.MaterialInput();
  MaterialFitInput refined_in = in;
  refined_in.lights = lights;
  const auto held_out = HeldOutSamples(lf, in, k, s.materials, s.clusters.leaf_material);
  const double clip = g.material_fit.clip_level;
  report->held_out_before = HeldOutCost(in, held_out, s.materials, s.clusters.leaf_material, clip);
  report->held_out_after =
      HeldOutCost(refined_in, held_out, materials, s.clusters.leaf_material, clip);
  report->kept = held_out.empty() || report->held_out_after < report->held_out_before;
}

// Refines light k with every specular material that sees it, where the sharpest of them is at
// least min_exponent sharp (scene/light_refine.h), and keeps the refinement where the held-out
// views agree; marks the materials it refitted.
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
  std::vector<SceneLight> lights = s->lights;
  std::vector<SceneMaterial> materials = s->materials;
  lights[k] = r.light;
  for (size_t j = 0; j < seeing.size(); ++j) materials[seeing[j]] = r.materials[j];
  GlobalFitReport::Refinement report{k, seeing, r.samples, r.cost_before, r.cost_after};
  report.result = r.light;
  JudgeOnHeldOutViews(lf, g, k, *s, lights, materials, &report);
  gr->refinements.push_back(report);
  if (!report.kept) return;
  s->lights = std::move(lights);
  s->materials = std::move(materials);
  for (size_t m : seeing) (*refined)[m] = true;
}

}  // namespace

void RefineLights(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s, GlobalFitReport* gr) {
  std::vector<bool> refined(s->members.size(), false);
  for (size_t k = 0; k < s->lights.size(); ++k) RefineOneLight(lf, options, g, k, s, &refined, gr);
  if (std::none_of(refined.begin(), refined.end(), [](bool b) { return b; })) return;
  TraceShadows(lf, options, g, s);
  FitMaterials(lf, options, g, s, [&](size_t m) { return s->candidate[m] && !refined[m]; });
}

namespace {

// What moving the lights changes in the scene fit.
struct LightedScene {
  std::vector<SceneLight> lights;
  std::vector<uint8_t> visible;
  std::vector<SceneMaterial> materials;
};

LightedScene LightedSceneOf(const GlobalFitState& s) { return {s.lights, s.visible, s.materials}; }

void Restore(LightedScene&& scene, GlobalFitState* s) {
  s->lights = std::move(scene.lights);
  s->visible = std::move(scene.visible);
  s->materials = std::move(scene.materials);
}

// The held-out samples' cost over every material that is specular in either fit.
double SpecularHeldOutCost(const LightField& lf, const GlobalFitOptions& g, const GlobalFitState& s,
                           const std::vector<SceneMaterial>& other) {
  const MaterialFitInput in = s.MaterialInput();
  double cost = 0.0;
  for (size_t m = 0; m < s.members.size(); ++m) {
    if (!s.materials[m].specular() && !other[m].specular()) continue;
    cost += MaterialHeldOutCost(lf, in, s.members[m], s.materials[m], g.material_fit.clip_level);
  }
  return cost;
}

// The radii of the lights the highlights gave none (radius 0), from their penumbrae
// (scene/penumbra_size.h), traced from where `lights` stand; one entry per light.
std::vector<PenumbraSize> SizeByPenumbrae(const LightField& lf, const GlobalFitState& s,
                                          const VisibilityOptions& vo,
                                          const std::vector<bool>& traced,
                                          std::span<const size_t> leaves,
                                          const ShadingFitOptions& so,
                                          std::vector<SceneLight>* lights) {
  std::vector<PenumbraSize> out(lights->size());
  if (!vo.trace_shadows) return out;  // no shadows declared: no penumbra to read
  const std::vector<uint8_t> visible =
      LightVisibility(lf.octree, s.model.position_m, s.normals.normal, *lights, vo, traced);
  const ShadingFitInput in{s.model.position_m,       s.normals.normal, s.model.background_rgb,
                           s.clusters.leaf_material, visible,          *lights};
  const ShadowRays rays(lf.octree, s.model.position_m, vo.start_offset_cells, vo.step_cells);
  for (size_t k = 0; k < lights->size(); ++k) {
    if ((*lights)[k].has_position() && !((*lights)[k].radius_m > 0.0f))
      out[k] = SizeFromPenumbrae(in, leaves, rays, k, so);
  }
  for (size_t k = 0; k < lights->size(); ++k) {
    if (out[k].measured) (*lights)[k].radius_m = static_cast<float>(out[k].radius_m);
  }
  return out;
}

// What a light's penumbrae measured, as the model keeps it (appearance/penumbra_emitter.h).
PenumbraEmitter EmitterOf(const PenumbraSize& p) {
  PenumbraEmitter e;
  if (!p.measured) return e;
  e.radius_m = static_cast<float>(p.radius_m);
  if (p.rectangle.measured) {
    e.long_m = static_cast<float>(p.rectangle.long_m);
    e.short_m = static_cast<float>(p.rectangle.short_m);
    e.long_axis = p.rectangle.long_axis.normalized();
  }
  return e;
}

// The lights' radii from their penumbrae, where the highlights gave none, kept where the
// held-out views' highlights, with the materials refitted, cost at most max_sized_held_out_rise
// more (a radius turns a sharp lobe's peak into a disc).
void SizeLightsByPenumbrae(const LightField& lf, const FitOptions& options,
                           const GlobalFitOptions& g, const VisibilityOptions& vo,
                           const std::vector<bool>& traced, std::span<const size_t> leaves,
                           const ShadingFitOptions& so, GlobalFitState* s,
                           GlobalFitReport::Shading* report) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<SceneLight> sized = s->lights;
  report->penumbrae = SizeByPenumbrae(lf, *s, vo, traced, leaves, so, &sized);
  report->penumbrae_s = SecondsSince(t0);
  if (std::none_of(report->penumbrae.begin(), report->penumbrae.end(),
                   [](const PenumbraSize& p) { return p.measured; }))
    return;
  LightedScene before = LightedSceneOf(*s);
  s->lights = sized;
  FitMaterials(lf, options, g, s, [&](size_t m) { return s->candidate[m]; });
  report->sized_held_out_after = SpecularHeldOutCost(lf, g, *s, before.materials);
  LightedScene with_sizes = LightedSceneOf(*s);
  Restore(std::move(before), s);
  report->sized_held_out_before = SpecularHeldOutCost(lf, g, *s, with_sizes.materials);
  report->sizes_kept = report->sized_held_out_after <=
                       (1.0 + g.shading.max_sized_held_out_rise) * report->sized_held_out_before;
  if (report->sizes_kept) Restore(std::move(with_sizes), s);
  // The lights keep what their shadows measured whether or not the highlights took the size.
  for (size_t k = 0; k < s->lights.size(); ++k)
    s->lights[k].penumbra = EmitterOf(report->penumbrae[k]);
  report->penumbrae_s = SecondsSince(t0);
}

}  // namespace

void RefineLightsByShading(const LightField& lf, const FitOptions& options,
                           const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr) {
  const std::vector<size_t> leaves =
      ShadingLeaves(s->clusters.leaf_material, s->members.size(), g.shading);
  if (leaves.empty() || s->lights.empty()) return;
  std::vector<bool> traced(s->leaves(), false);
  for (size_t i : leaves) traced[i] = true;
  VisibilityOptions vo = g.visibility;
  vo.threads = options.threads;
  const std::vector<uint8_t> visible =
      LightVisibility(lf.octree, s->model.position_m, s->normals.normal, s->lights, vo, traced);
  const ShadingFitInput in{s->model.position_m,       s->normals.normal, s->model.background_rgb,
                           s->clusters.leaf_material, visible,           s->lights};
  ShadingFitOptions so = g.shading;
  so.solver.threads = options.threads;
  const ShadingFitResult r = TrySpotLights(
      in, leaves, so, TryAreaLights(in, leaves, so, FitLightsToShading(in, leaves, so)));
  GlobalFitReport::Shading& report = gr->shading;
  report = {r.fitted,     false, false, r.leaves,         r.cost_before,
            r.cost_after, 0.0,   0.0,   r.cost_as_points, r.lights};
  // The shading must explain the backgrounds before the highlights are asked: a texture it
  // cannot explain needs no shadows traced and no materials refitted to be turned down.
  if (!r.fitted || !(r.cost_after <= (1.0 - g.shading.min_cost_drop) * r.cost_before)) return;
  // The moved lights with their shadows and refitted materials, against the lights as they were.
  LightedScene before = LightedSceneOf(*s);
  s->lights = r.lights;
  TraceShadows(lf, options, g, s);
  FitMaterials(lf, options, g, s, [&](size_t m) { return s->candidate[m]; });
  report.held_out_after = SpecularHeldOutCost(lf, g, *s, before.materials);
  LightedScene moved = LightedSceneOf(*s);
  Restore(std::move(before), s);
  report.held_out_before = SpecularHeldOutCost(lf, g, *s, moved.materials);
  report.judged = true;
  report.kept =
      report.held_out_after <= (1.0 + g.shading.max_held_out_rise) * report.held_out_before;
  if (report.kept) Restore(std::move(moved), s);
  SizeLightsByPenumbrae(lf, options, g, vo, traced, leaves, so, s, &report);
}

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

Status ChooseLobeSources(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                         GlobalFitState* s, GlobalFitReport* gr) {
  FitOptions without_held_out = options;
  without_held_out.leave_out_held_out_views = true;
  without_held_out.progress = false;
  auto judge = FitModel(lf, without_held_out, MakeAutoFitter, nullptr, s->normals.normal);
  if (!judge.ok()) return judge.status();
  const MaterialFitInput scene = s->MaterialInput();
  const LobeChoiceInput in{scene,
                           s->materials,
                           s->clusters.leaf_material,
                           judge.value(),
                           g.material_fit.clip_level,
                           options.threads};
  auto choices = ChooseLobes(lf, in);
  if (!choices.ok()) return choices.status();
  gr->lobe_choices = std::move(choices.value());
  for (size_t m = 0; m < s->materials.size(); ++m) {
    if (gr->lobe_choices[m].chosen != LobeSource::kScene) s->materials[m].specular_rgb.setZero();
  }
  for (size_t i = 0; i < s->leaves(); ++i) {
    const uint16_t m = s->clusters.leaf_material[i];
    const LobeChoice& c = gr->lobe_choices[m == kNoMaterialIndex ? s->materials.size() : m];
    if (c.chosen != LobeSource::kPerPoint) s->lobes[i].clear();
  }
  return Status::Ok();
}

Status FitEnvironmentTerms(const LightField& lf, const FitOptions& options,
                           const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr) {
  // The samples of the candidate materials' leaves again: the lobe choice read every bucket.
  if (Status st = lf.HoldResident(s->wanted, g.max_resident_samples); !st.ok()) return st;
  const MaterialFitInput scene = s->MaterialInput();
  EnvironmentFit fit = FitEnvironment(
      lf, {scene, s->materials, s->members, g.material_fit.clip_level, options.threads});
  s->environment = fit.environment;
  s->reflects_environment.assign(s->materials.size(), false);
  for (size_t m = 0; m < fit.materials.size(); ++m) {
    const MaterialEnvironment& e = fit.materials[m];
    if (!e.kept) continue;
    for (const auto& [leaf, shift] : e.background_shift) s->model.background_rgb[leaf] -= shift;
    s->reflects_environment[m] = true;
  }
  gr->environments = std::move(fit.materials);
  return Status::Ok();
}

void FindLightsInShadingStage(const LightField& lf, const FitOptions& options,
                              const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr) {
  if (s->clusters.leaf_material.empty()) GroupMaterials(lf, g, s);
  const std::vector<size_t> leaves =
      ShadingLeaves(s->clusters.leaf_material, s->clusters.mean_rgb.size(), g.shading);
  gr->shading_searched = true;
  if (leaves.empty()) return;
  std::vector<bool> traced(s->leaves(), false);
  for (size_t i : leaves) traced[i] = true;
  VisibilityOptions vo = g.visibility;
  vo.threads = options.threads;
  const VisibilityOf visibility = [&](std::span<const SceneLight> lights) {
    return LightVisibility(lf.octree, s->model.position_m, s->normals.normal, lights, vo, traced);
  };
  const ShadingFitInput in{s->model.position_m,
                           s->normals.normal,
                           s->model.background_rgb,
                           s->clusters.leaf_material,
                           {},
                           {}};
  ShadingFitOptions fit = g.shading;
  fit.solver.threads = options.threads;
  ShadingSearchResult r = FindLightsInShading(in, leaves, visibility, fit, g.shading_search);
  gr->shading_search = std::move(r.steps);
  s->lights = std::move(r.lights);
  // Each point light found is tried as an area light, then each as a spot ("Lights" in
  // native/README.md); the search's own lights stay where none is either.
  if (!s->lights.empty()) {
    const std::vector<uint8_t> seen = visibility(s->lights);
    ShadingFitInput with = in;
    with.lights = s->lights;
    with.visible_lights = seen;
    ShadingFitResult placed = TrySpotLights(
        with, leaves, fit,
        TryAreaLights(with, leaves, fit, FitLightsToShading(with, leaves, fit), {.screen = false}));
    if (std::any_of(placed.lights.begin(), placed.lights.end(), [](const SceneLight& l) {
          return l.type == LightType::kArea || l.type == LightType::kSpot;
        }))
      s->lights = std::move(placed.lights);
  }
  // No material is specular: no leaf needs to know which of them it sees.
  s->visible.assign(s->leaves(), 0);
}

Model PerPointOnly(GlobalFitState* s) {
  auto a =
      std::make_unique<GlobalAppearance>(s->method, s->lights, std::vector<SceneMaterial>{}, true);
  for (size_t i = 0; i < s->leaves(); ++i)
    a->AddLeaf(s->normals.normal[i], GlobalAppearance::kNoMaterial, 0, s->lobes[i]);
  s->model.method = s->method;
  s->model.appearance = std::move(a);
  s->model.appearance->AttachPositions(s->model.position_m, s->model.voxel_m);
  return std::move(s->model);
}

void DropUnearnedLights(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                        GlobalFitState* s, GlobalFitReport* gr) {
  std::vector<bool> keep(s->lights.size(), true);
  const MaterialFitInput in = s->MaterialInput();
  for (size_t k = 0; k < s->lights.size(); ++k) {
    const LightWorth w = MeasureLightWorth(lf, in, k, s->materials, s->clusters.leaf_material,
                                           g.material_fit.clip_level);
    gr->held_out.push_back({k, w.samples, w.Gain()});
    // No held-out sample sees it: nothing to judge by (DropUnseenLights decides).
    keep[k] = w.samples == 0 || w.Gain() >= kMinLightGain;
  }
  if (std::all_of(keep.begin(), keep.end(), [](bool b) { return b; })) return;
  std::vector<SceneLight> kept = KeepLights(s->lights, keep, &s->visible);
  gr->lights_unearned = s->lights.size() - kept.size();
  s->lights = std::move(kept);
  s->materials.assign(s->members.size(), SceneMaterial{});
  FitMaterials(lf, options, g, s, [](size_t) { return true; });
}

Model AssembleGlobalModel(GlobalFitState* s, GlobalFitReport* gr) {
  for (const auto& m : s->materials) gr->specular_materials += m.specular();
  auto a = std::make_unique<GlobalAppearance>(s->method, s->lights, s->materials,
                                              s->method == Method::kAuto);
  if (s->reflects_environment.size() == s->materials.size())
    a->SetEnvironment(s->environment, s->reflects_environment);
  for (size_t i = 0; i < s->leaves(); ++i) {
    a->AddLeaf(s->normals.normal[i], s->clusters.leaf_material[i], s->visible[i], s->lobes[i]);
    gr->leaves_with_global_lobes += a->UsesGlobalLobes(i);
  }
  s->model.method = s->method;
  s->model.appearance = std::move(a);
  s->model.appearance->AttachPositions(s->model.position_m, s->model.voxel_m);
  return std::move(s->model);
}

}  // namespace lumitree
