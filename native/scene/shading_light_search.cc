#include "scene/shading_light_search.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "geometry/fibonacci_sphere.h"
#include "geometry/tangent_basis.h"
#include "scene/materials.h"
#include "scene/spot_light_try.h"

namespace lumitree {

namespace {

// At most one ambient term and GlobalAppearance::kMaxLights lights: sized on the stack.
constexpr int kMaxTerms = 1 + GlobalAppearance::kMaxLights;
using TermVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTerms, 1>;
using TermMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTerms, kMaxTerms>;

// The leaf's regressors: 1, then each light's falloff where the leaf sees it, or times the share
// of its disc the leaf sees.
TermVector RegressorsOf(const ShadingFitInput& in, size_t i) {
  const size_t nl = in.lights.size();
  TermVector f = TermVector::Zero(1 + static_cast<Eigen::Index>(nl));
  f[0] = 1.0;
  const Eigen::Vector3d p = in.position_m[i].cast<double>(), n = in.normal[i].cast<double>();
  for (size_t k = 0; k < nl; ++k) {
    const double seen = in.visible_share.empty()
                            ? static_cast<double>((in.visible_lights[i] >> k) & 1u)
                            : static_cast<double>(in.visible_share[i * nl + k]);
    if (seen > 0.0) f[1 + static_cast<Eigen::Index>(k)] = seen * ShadingFalloff(in.lights[k], p, n);
  }
  return f;
}

double Huber(double r, double scale) {
  const double a = std::abs(r);
  return a <= scale ? 0.5 * r * r : scale * (a - 0.5 * scale);
}

// Least squares with every coefficient >= 0: the most negative one leaves the active set and the
// rest are solved again, until none is negative.
TermVector SolveNonNegative(const TermMatrix& gram, const TermVector& rhs) {
  const Eigen::Index n = gram.rows();
  bool active[kMaxTerms];
  std::fill(active, active + n, true);
  TermVector x = TermVector::Zero(n);
  for (Eigen::Index round = 0; round < n; ++round) {
    Eigen::Index idx[kMaxTerms], m = 0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (active[j]) idx[m++] = j;
    }
    TermMatrix g(m, m);
    TermVector r(m);
    for (Eigen::Index a = 0; a < m; ++a) {
      r[a] = rhs[idx[a]];
      for (Eigen::Index b = 0; b < m; ++b) g(a, b) = gram(idx[a], idx[b]);
    }
    // A light that no leaf sees gives a zero row: a whisper of ridge keeps the solve defined.
    g.diagonal().array() += 1e-12 * (1.0 + g.diagonal().maxCoeff());
    const TermVector y = g.ldlt().solve(r);
    x.setZero();
    Eigen::Index worst = -1;
    for (Eigen::Index a = 0; a < m; ++a) {
      x[idx[a]] = y[a];
      if (y[a] < 0.0 && (worst < 0 || y[a] < x[worst])) worst = idx[a];
    }
    if (worst < 0) return x;
    active[worst] = false;
  }
  return TermVector::Zero(n);
}

}  // namespace

double ShadingFalloff(const SceneLight& l, const Eigen::Vector3d& position_m,
                      const Eigen::Vector3d& normal) {
  if (l.type == LightType::kDirectional)
    return std::max(0.0, normal.dot(l.direction.cast<double>()));
  const Eigen::Vector3d d = l.position_m.cast<double>() - position_m;
  const double facing = normal.dot(d), dist2 = d.squaredNorm();
  if (!(facing > 0.0 && dist2 > 0.0)) return 0.0;
  // The emitter's cosine off its normal or a spot's axis, towards the leaf.
  const double cos_e = -l.direction.cast<double>().dot(d) / std::sqrt(dist2);
  double emitted = 1.0;
  if (l.type == LightType::kArea) emitted = std::max(0.0, cos_e);
  if (l.type == LightType::kSpot)
    emitted = SpotConeShare(cos_e, static_cast<double>(l.spot_cos_half_angle),
                            static_cast<double>(l.spot_blend));
  return emitted * facing / (dist2 * std::sqrt(dist2));
}

ShadingCoefficients FitShadingCoefficients(const ShadingFitInput& in,
                                           std::span<const size_t> leaves,
                                           const ShadingSearchOptions& o) {
  ShadingCoefficients c;
  std::vector<std::vector<size_t>> by_slot;
  for (size_t i : leaves) {
    const uint16_t m = in.leaf_material[i];
    if (m >= c.material_slot.size()) c.material_slot.resize(m + 1, -1);
    if (c.material_slot[m] < 0) {
      c.material_slot[m] = static_cast<int>(by_slot.size());
      by_slot.emplace_back();
    }
    by_slot[c.material_slot[m]].push_back(i);
  }
  const auto terms = static_cast<Eigen::Index>(1 + in.lights.size());
  c.a.assign(by_slot.size(), std::vector<Eigen::Vector3d>(terms, Eigen::Vector3d::Zero()));
  for (size_t s = 0; s < by_slot.size(); ++s) {
    std::vector<TermVector> f;
    for (size_t i : by_slot[s]) f.push_back(RegressorsOf(in, i));
    for (int ch = 0; ch < 3; ++ch) {
      TermVector x = TermVector::Zero(terms);
      for (size_t round = 0; round <= o.reweightings; ++round) {
        TermMatrix gram = TermMatrix::Zero(terms, terms);
        TermVector rhs = TermVector::Zero(terms);
        for (size_t k = 0; k < f.size(); ++k) {
          const double b = in.background_rgb[by_slot[s][k]][ch];
          const double r = round == 0 ? 0.0 : std::abs(f[k].dot(x) - b);
          const double w = r <= o.huber_scale ? 1.0 : o.huber_scale / r;
          gram.noalias() += w * f[k] * f[k].transpose();
          rhs += w * b * f[k];
        }
        x = SolveNonNegative(gram, rhs);
      }
      for (Eigen::Index j = 0; j < terms; ++j) c.a[s][j][ch] = x[j];
    }
  }
  return c;
}

double ShadingCostOf(const ShadingFitInput& in, const ShadingCoefficients& c,
                     std::span<const size_t> leaves, const ShadingSearchOptions& o) {
  double cost = 0.0;
  for (size_t i : leaves) {
    const uint16_t m = in.leaf_material[i];
    const int s = m < c.material_slot.size() ? c.material_slot[m] : -1;
    Eigen::Vector3d predicted = Eigen::Vector3d::Zero();
    if (s >= 0) {
      const TermVector f = RegressorsOf(in, i);
      for (Eigen::Index j = 0; j < f.size(); ++j) predicted += f[j] * c.a[s][j];
    }
    const Eigen::Vector3d r = predicted - in.background_rgb[i].cast<double>();
    for (int ch = 0; ch < 3; ++ch) cost += Huber(r[ch], o.huber_scale);
  }
  return cost;
}

double LinearShadingCost(const ShadingFitInput& in, std::span<const SceneLight> lights,
                         std::span<const size_t> leaves, double huber_scale) {
  ShadingFitInput with = in;
  with.lights = lights;
  ShadingSearchOptions so;
  so.huber_scale = huber_scale;
  so.reweightings = 1;
  return ShadingCostOf(with, FitShadingCoefficients(with, leaves, so), leaves, so);
}

std::vector<size_t> LeafStride(std::span<const size_t> leaves, size_t count) {
  std::vector<size_t> out;
  const size_t step = std::max<size_t>(1, leaves.size() / std::max<size_t>(1, count));
  for (size_t j = 0; j < leaves.size(); j += step) out.push_back(leaves[j]);
  return out;
}

namespace {

// The search's state: the lights so far and what each leaf sees of them, the leaves it fits
// and the leaves that judge.
struct SearchScene {
  const ShadingFitInput* base;
  std::vector<SceneLight> lights;
  std::vector<uint8_t> visible;
  std::vector<size_t> fit, judge;
  std::vector<size_t> search;  // a stride of `fit`, for the many costs of the searches

  ShadingFitInput Input() const {
    ShadingFitInput in = *base;
    in.lights = lights;
    in.visible_lights = visible;
    return in;
  }
  double FitCost(const ShadingSearchOptions& o) const {
    const ShadingFitInput in = Input();
    return ShadingCostOf(in, FitShadingCoefficients(in, fit, o), fit, o);
  }
  double JudgeCost(const ShadingSearchOptions& o) const {
    const ShadingFitInput in = Input();
    return ShadingCostOf(in, FitShadingCoefficients(in, fit, o), judge, o);
  }
  double SearchCost(const ShadingSearchOptions& o) const {
    const ShadingFitInput in = Input();
    return ShadingCostOf(in, FitShadingCoefficients(in, search, o), search, o);
  }
};

// The search leaves' cost with `light` added.
double CostWithLight(SearchScene* s, const SceneLight& light, const ShadingSearchOptions& o) {
  s->lights.push_back(light);
  const double cost = s->SearchCost(o);
  s->lights.pop_back();
  return cost;
}

SceneLight Directional(const Eigen::Vector3d& d) {
  SceneLight l;
  l.type = LightType::kDirectional;
  l.direction = d.normalized().cast<float>();
  return l;
}

// The cheapest direction over the Fibonacci grid, on a lighter reweighting.
Eigen::Vector3d GridDirection(SearchScene* s, const ShadingSearchOptions& o) {
  Eigen::Vector3d best = Eigen::Vector3d::UnitZ();
  double best_cost = std::numeric_limits<double>::infinity();
  ShadingSearchOptions coarse = o;
  coarse.reweightings = o.grid_reweightings;
  for (size_t i = 0; i < o.directions; ++i) {
    const Eigen::Vector3d d = FibonacciSphereDirection(i, o.directions);
    const double cost = CostWithLight(s, Directional(d), coarse);
    if (cost < best_cost) best_cost = cost, best = d;
  }
  return best;
}

// A pattern search of the directional light's direction from `start`: a step along either
// tangent axis where it lowers the cost, the step halving when none does.
Eigen::Vector3d PatternSearch(SearchScene* s, Eigen::Vector3d best, double step_rad,
                              const ShadingSearchOptions& o) {
  double best_cost = CostWithLight(s, Directional(best), o);
  for (size_t k = 0; k < o.pattern_steps; ++k, step_rad *= 0.5) {
    bool moved = true;
    for (size_t move = 0; moved && move < o.pattern_moves; ++move) {
      moved = false;
      const TangentBasis tb = TangentBasisOf(best.cast<float>());
      for (const Eigen::Vector3d axis : {tb.u.cast<double>(), tb.v.cast<double>()}) {
        for (double sign : {1.0, -1.0}) {
          const Eigen::Vector3d d = (best + sign * step_rad * axis).normalized();
          const double cost = CostWithLight(s, Directional(d), o);
          if (cost < best_cost) best_cost = cost, best = d, moved = true;
        }
      }
    }
  }
  return best;
}

// The cheapest point light along `d` from the leaves' centre.
SceneLight BestPointAlong(SearchScene* s, const Eigen::Vector3d& d, const ShadingSearchOptions& o) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (size_t i : s->fit) centre += s->base->position_m[i].cast<double>();
  centre /= static_cast<double>(s->fit.size());
  double radius2 = 0.0;
  for (size_t i : s->fit) radius2 += (s->base->position_m[i].cast<double>() - centre).squaredNorm();
  const double radius = std::sqrt(radius2 / static_cast<double>(s->fit.size()));
  SceneLight best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (double share : o.distance_radii) {
    SceneLight l;
    l.position_m = (centre + share * radius * d).cast<float>();
    const double cost = CostWithLight(s, l, o);
    if (cost < best_cost) best_cost = cost, best = l;
  }
  return best;
}

// The point lights moved together by FitLightsToShading, with shadows traced from where they
// are, until each light from `watched` on moves less than a thousandth of its distance.
void PlacePoints(SearchScene* s, const VisibilityOf& visibility, const ShadingFitOptions& fit,
                 const ShadingSearchOptions& o, size_t watched) {
  ShadingFitOptions capped = fit;
  capped.solver.max_iterations = o.placement_iterations;
  for (size_t round = 0; round < o.position_rounds; ++round) {
    s->visible = visibility(s->lights);
    const ShadingFitResult r = FitLightsToShading(s->Input(), s->fit, capped);
    if (!r.fitted) break;
    bool settled = true;
    for (size_t k = watched; k < s->lights.size(); ++k) {
      const Eigen::Vector3f& before = s->lights[k].position_m;
      settled = settled && (r.lights[k].position_m - before).norm() < 1e-3f * before.norm();
    }
    s->lights = r.lights;
    if (settled) break;
  }
  s->visible = visibility(s->lights);
}

// The new light (the last) placed with the others.
void PlacePoint(SearchScene* s, const VisibilityOf& visibility, const ShadingFitOptions& fit,
                const ShadingSearchOptions& o) {
  PlacePoints(s, visibility, fit, o, s->lights.size() - 1);
}

// The directional light's direction searched again with its shadows, from where it was.
void PlaceDirectional(SearchScene* s, const VisibilityOf& visibility,
                      const ShadingSearchOptions& o) {
  s->visible = visibility(s->lights);
  SceneLight light = s->lights.back();
  s->lights.pop_back();
  const double one_degree = std::numbers::pi / 180.0;
  light.direction = PatternSearch(s, light.direction.cast<double>(), one_degree, o).cast<float>();
  s->lights.push_back(light);
  s->visible = visibility(s->lights);
}

// The next light: its direction without shadows, then, with them, the directional light along
// it against the best point light, whichever costs the fit's leaves less.
SearchScene AddLight(const SearchScene& s, const VisibilityOf& visibility,
                     const ShadingFitOptions& fit, const ShadingSearchOptions& o) {
  SearchScene unshadowed = s;
  const uint8_t bit = static_cast<uint8_t>(1u << s.lights.size());
  for (uint8_t& v : unshadowed.visible) v |= bit;
  const double grid_step = std::sqrt(4.0 * std::numbers::pi / static_cast<double>(o.directions));
  const Eigen::Vector3d d = PatternSearch(&unshadowed, GridDirection(&unshadowed, o), grid_step, o);
  SearchScene point = unshadowed, sun = unshadowed;
  point.lights.push_back(BestPointAlong(&point, d, o));
  sun.lights.push_back(Directional(d));
  // A light that explains little before its shadows cannot earn its place after them: it is
  // judged as it stands, and the placements' solves are saved.
  const double point_cost = point.SearchCost(o), sun_cost = sun.SearchCost(o);
  if (!(std::min(point_cost, sun_cost) < (1.0 - o.min_unshadowed_gain) * s.SearchCost(o))) {
    SearchScene& chosen = point_cost < sun_cost ? point : sun;
    chosen.visible = visibility(chosen.lights);
    return chosen;
  }
  PlacePoint(&point, visibility, fit, o);
  PlaceDirectional(&sun, visibility, o);
  return point.FitCost(o) < sun.FitCost(o) ? point : sun;
}

// Every light placed again with the others.
void PlaceAllPoints(SearchScene* s, const VisibilityOf& visibility, const ShadingFitOptions& fit,
                    const ShadingSearchOptions& o) {
  PlacePoints(s, visibility, fit, o, 0);
}

// The judging leaves' cost of `s` with light k left out (its coefficients refitted without it).
double JudgeCostWithout(const SearchScene& s, size_t k, const VisibilityOf& visibility,
                        const ShadingSearchOptions& o) {
  SearchScene without = s;
  without.lights.erase(without.lights.begin() + static_cast<std::ptrdiff_t>(k));
  without.visible = visibility(without.lights);
  return without.JudgeCost(o);
}

// Each light of `s` against the set without it, placed together: the lights that do not earn
// their place are dropped, the one that gains least first, and the rest placed again. Returns
// the judging leaves' cost and each light's step.
double PlaceAndPrune(SearchScene* s, const VisibilityOf& visibility, const ShadingFitOptions& fit,
                     const ShadingSearchOptions& o, std::vector<ShadingSearchStep>* steps) {
  for (;;) {
    PlaceAllPoints(s, visibility, fit, o);
    const double after = s->JudgeCost(o);
    steps->clear();
    for (size_t k = 0; k < s->lights.size(); ++k) {
      ShadingSearchStep step{s->lights[k], JudgeCostWithout(*s, k, visibility, o), after, false};
      step.kept = step.Gain() >= o.min_held_out_gain;
      steps->push_back(step);
    }
    const auto weakest_step =
        std::min_element(steps->begin(), steps->end(),
                         [](const auto& a, const auto& b) { return a.Gain() < b.Gain(); });
    if (weakest_step == steps->end() || weakest_step->kept) return after;
    const auto weakest = weakest_step - steps->begin();
    s->lights.erase(s->lights.begin() + weakest);
  }
}

// Each light in turn taken out and searched for again with the others in place, all then placed
// together, kept where the fit's leaves cost less: a light added for the lights before it (the
// compromise of several, overhead) moves to where the others leave shading unexplained.
void SearchEachAgain(SearchScene* s, const VisibilityOf& visibility, const ShadingFitOptions& fit,
                     const ShadingSearchOptions& o) {
  PlaceAllPoints(s, visibility, fit, o);
  double cost = s->FitCost(o);
  for (size_t round = 0; round < o.research_rounds; ++round) {
    for (size_t k = 0; k < s->lights.size(); ++k) {
      SearchScene t = *s;
      t.lights.erase(t.lights.begin() + static_cast<std::ptrdiff_t>(k));
      t.visible = visibility(t.lights);
      t = AddLight(t, visibility, fit, o);
      PlaceAllPoints(&t, visibility, fit, o);
      const double t_cost = t.FitCost(o);
      if (t_cost < cost) *s = std::move(t), cost = t_cost;
    }
  }
}

// The point lights of a set that a spot explains better become spots (scene/spot_light_try.h):
// a spot's lit ellipse otherwise takes a second point light to explain, and neither earns its
// place.
void TrySpots(SearchScene* s, const VisibilityOf& visibility, const ShadingFitOptions& fit) {
  const ShadingFitInput in = s->Input();
  ShadingFitResult start = FitLightsToShading(in, s->fit, fit);
  if (!start.fitted) return;
  const ShadingFitResult r = TrySpotLights(in, s->fit, fit, start);
  if (std::none_of(r.lights.begin(), r.lights.end(),
                   [](const SceneLight& l) { return l.type == LightType::kSpot; }))
    return;
  s->lights = r.lights;
  s->visible = visibility(s->lights);
}

// Lights added one at a time are placed for the lights before them, and one that explained much
// of the shading then (two lights' compromise) may explain little once the others are found.
// So the lights found are placed together and pruned (PlaceAndPrune); and where adding one at a
// time stopped at a light that did not earn its place (`tried`: several lights over one floor
// first show as their compromise), the lights from there on are added without judgement, up to
// max_lights, and each set of two or more searched again light by light (SearchEachAgain), then
// placed together and pruned, while each set of two or more explains min_set_gain of what the
// set one light smaller left. The set the judging leaves prefer.
ShadingSearchResult JointSearch(const SearchScene& kept, std::optional<SearchScene> tried,
                                const VisibilityOf& visibility, const ShadingFitOptions& fit,
                                const ShadingSearchOptions& o, size_t max_lights) {
  ShadingSearchResult best;
  double best_cost = std::numeric_limits<double>::infinity();
  const auto consider = [&](SearchScene s) {
    std::vector<ShadingSearchStep> steps;
    const double cost = PlaceAndPrune(&s, visibility, fit, o, &steps);
    if (cost < best_cost) best_cost = cost, best = {s.lights, std::move(steps)};
  };
  if (!kept.lights.empty()) consider(kept);
  if (!tried) return best;
  double before = kept.FitCost(o);
  for (SearchScene s = std::move(*tried);;) {
    if (s.lights.size() >= 2) {
      SearchEachAgain(&s, visibility, fit, o);
      TrySpots(&s, visibility, fit);
    }
    consider(s);
    const double cost = s.FitCost(o);
    const bool gained = cost < (1.0 - o.min_set_gain) * before;
    if (s.lights.size() >= max_lights || (s.lights.size() >= 2 && !gained)) break;
    before = cost;
    s = AddLight(s, visibility, fit, o);
  }
  return best;
}

}  // namespace

ShadingSearchResult FindLightsInShading(const ShadingFitInput& in, std::span<const size_t> leaves,
                                        const VisibilityOf& visibility,
                                        const ShadingFitOptions& fit,
                                        const ShadingSearchOptions& o) {
  ShadingSearchResult out;
  SearchScene s{&in, {}, std::vector<uint8_t>(in.position_m.size(), 0), {}, {}, {}};
  for (size_t k = 0; k < leaves.size(); ++k) (k % 2 == 0 ? s.fit : s.judge).push_back(leaves[k]);
  if (s.fit.empty() || s.judge.empty()) return out;
  const size_t stride = std::max<size_t>(1, s.fit.size() / o.search_leaves);
  for (size_t k = 0; k < s.fit.size(); k += stride) s.search.push_back(s.fit[k]);
  const size_t max_lights = std::min<size_t>(o.max_lights, GlobalAppearance::kMaxLights);
  std::optional<SearchScene> tried;
  while (s.lights.size() < max_lights) {
    ShadingSearchStep step;
    step.held_out_before = s.JudgeCost(o);
    SearchScene next = AddLight(s, visibility, fit, o);
    step.light = next.lights.back();
    step.held_out_after = next.JudgeCost(o);
    step.kept = step.Gain() >= o.min_held_out_gain;
    out.steps.push_back(step);
    if (!step.kept) {
      tried = std::move(next);
      break;
    }
    s = std::move(next);
  }
  out.lights = s.lights;
  if (!o.joint_search || (s.lights.empty() && !tried)) return out;
  ShadingSearchResult joint = JointSearch(s, std::move(tried), visibility, fit, o, max_lights);
  out.lights = std::move(joint.lights);
  out.steps.insert(out.steps.end(), joint.steps.begin(), joint.steps.end());
  return out;
}

}  // namespace lumitree
