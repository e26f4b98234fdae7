#include "scene/shading_light_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "appearance/spot_cone.h"
#include "scene/materials.h"

namespace lumitree {

template <typename T>
bool ShadingCost::operator()(T const* const* p, T* residual) const {
  const T* coefficient = p[0];
  T predicted[3] = {coefficient[0], coefficient[1], coefficient[2]};
  for (size_t k = 0; k < visible.size(); ++k) {
    if (!visible[k]) continue;
    T falloff(fixed_cosine[k]);
    if (point_light[k] >= 0) {
      const T* light_m = p[1 + point_light[k]];
      T d[3], facing(0.0), dist2(0.0);
      for (int a = 0; a < 3; ++a) {
        d[a] = light_m[a] - position_m[a];
        facing += normal[a] * d[a];
        dist2 += d[a] * d[a];
      }
      falloff = facing > T(0.0) ? facing / (dist2 * sqrt(dist2)) : T(0.0);
      if (area_light[k] >= 0 && falloff > T(0.0)) {
        // A flat emitter's cosine towards the leaf: its unit normal against -d / |d|.
        const T* emitter_normal = p[1 + located_lights + area_light[k]];
        T emitted(0.0);
        for (int a = 0; a < 3; ++a) emitted -= emitter_normal[a] * d[a];
        falloff = emitted > T(0.0) ? falloff * emitted / sqrt(dist2) : T(0.0);
      }
      if (spot_light[k] >= 0 && falloff > T(0.0)) {
        // A spot's cone share towards the leaf, from the cosine off its unit axis.
        const int first = 1 + located_lights + area_lights;
        const T* axis = p[first + spot_light[k]];
        const T* cone = p[first + spot_lights + spot_light[k]];
        T along(0.0);
        for (int a = 0; a < 3; ++a) along -= axis[a] * d[a];
        falloff *= SpotConeShare(along / sqrt(dist2), cone[0], cone[1]);
      }
    }
    for (int c = 0; c < 3; ++c) predicted[c] += coefficient[3 * (1 + k) + c] * falloff;
  }
  for (int c = 0; c < 3; ++c) residual[c] = predicted[c] - background_rgb[c];
  return true;
}

ceres::CostFunction* ShadingCost::Create(ShadingCost cost) {
  const int coefficients = static_cast<int>(3 * (1 + cost.visible.size()));
  const size_t nl = cost.point_light.size();
  cost.area_light.resize(nl, -1);
  cost.spot_light.resize(nl, -1);
  int located = 0, area = 0, spot = 0;
  for (size_t k = 0; k < nl; ++k) {
    located += cost.point_light[k] >= 0;
    area += cost.area_light[k] >= 0;
    spot += cost.spot_light[k] >= 0;
  }
  cost.located_lights = located;
  cost.area_lights = area;
  cost.spot_lights = spot;
  // Derivatives 8 at a time: a problem of two or three lights has 12-21 parameters, so each
  // evaluation repeats the functor 2-3 times instead of 3-6 (4 at a time); the derivatives are
  // the same numbers either way.
  auto* f =
      new ceres::DynamicAutoDiffCostFunction<ShadingCost, 8>(new ShadingCost(std::move(cost)));
  f->AddParameterBlock(coefficients);
  for (int k = 0; k < located + area + spot; ++k) f->AddParameterBlock(3);
  for (int k = 0; k < spot; ++k) f->AddParameterBlock(2);
  f->SetNumResiduals(3);
  return f;
}

namespace {

// The problem's parameters: per used material its coefficients, per point, area or spot light
// its position, per area light its normal, per spot light its axis and its cone (the cosine of
// its half-angle, its blend).
struct ShadingParameters {
  std::vector<int> material_slot;  // per material index: its slot, or -1
  std::vector<std::vector<double>> coefficient;
  std::vector<int> point_light;  // per light: index among the located lights, or -1
  std::vector<std::array<double, 3>> position_m;
  std::vector<int> area_light;  // per light: index among the area lights, or -1
  std::vector<std::array<double, 3>> emitter_normal;
  std::vector<int> spot_light;  // per light: index among the spot lights, or -1
  std::vector<std::array<double, 3>> spot_axis;
  std::vector<std::array<double, 2>> spot_cone;

  // The unit blocks a SphereManifold keeps on the sphere.
  std::vector<double*> UnitBlocks() {
    std::vector<double*> out;
    for (auto& x : emitter_normal) out.push_back(x.data());
    for (auto& x : spot_axis) out.push_back(x.data());
    return out;
  }
  // Every block but the coefficients, in ShadingCost's order.
  std::vector<double*> LightBlocks() {
    std::vector<double*> out;
    for (auto& x : position_m) out.push_back(x.data());
    for (double* x : UnitBlocks()) out.push_back(x);
    for (auto& x : spot_cone) out.push_back(x.data());
    return out;
  }
};

ShadingParameters StartingParameters(const ShadingFitInput& in, std::span<const size_t> leaves) {
  ShadingParameters p;
  for (size_t i : leaves) {
    const uint16_t m = in.leaf_material[i];
    if (m >= p.material_slot.size()) p.material_slot.resize(m + 1, -1);
    if (p.material_slot[m] >= 0) continue;
    p.material_slot[m] = static_cast<int>(p.coefficient.size());
    // No light from elsewhere and a unit coefficient per light: the first solve, with the
    // lights held, is linear in the coefficients and leaves this start at once.
    p.coefficient.emplace_back(3 * (1 + in.lights.size()), 1.0);
    for (int c = 0; c < 3; ++c) p.coefficient.back()[c] = 0.0;
  }
  for (const SceneLight& l : in.lights) {
    p.point_light.push_back(l.has_position() ? static_cast<int>(p.position_m.size()) : -1);
    if (l.has_position())
      p.position_m.push_back({l.position_m.x(), l.position_m.y(), l.position_m.z()});
    const bool area = l.type == LightType::kArea;
    p.area_light.push_back(area ? static_cast<int>(p.emitter_normal.size()) : -1);
    if (area) p.emitter_normal.push_back({l.direction.x(), l.direction.y(), l.direction.z()});
    const bool spot = l.type == LightType::kSpot;
    p.spot_light.push_back(spot ? static_cast<int>(p.spot_axis.size()) : -1);
    if (!spot) continue;
    p.spot_axis.push_back({l.direction.x(), l.direction.y(), l.direction.z()});
    p.spot_cone.push_back({l.spot_cos_half_angle, l.spot_blend});
  }
  return p;
}

ShadingCost CostOfLeaf(const ShadingFitInput& in, const ShadingParameters& p, size_t i) {
  ShadingCost c;
  c.position_m = in.position_m[i].cast<double>();
  c.normal = in.normal[i].cast<double>();
  c.background_rgb = in.background_rgb[i].cast<double>();
  c.point_light = p.point_light;
  c.area_light = p.area_light;
  c.spot_light = p.spot_light;
  for (size_t k = 0; k < in.lights.size(); ++k) {
    c.visible.push_back(((in.visible_lights[i] >> k) & 1u) != 0);
    const SceneLight& l = in.lights[k];
    c.fixed_cosine.push_back(
        l.has_position() ? 0.0 : std::max(0.0, c.normal.dot(l.direction.cast<double>())));
  }
  return c;
}

// Coefficients are albedos times powers, and light from elsewhere: none is negative. A point
// light stays within max_move_share of its distance to the leaves' centre, along each axis.
void BoundParameters(const ShadingFitInput& in, std::span<const size_t> leaves,
                     const ShadingFitOptions& o, ShadingParameters* p, ceres::Problem* problem) {
  for (auto& c : p->coefficient) {
    for (size_t j = 0; j < c.size(); ++j) problem->SetParameterLowerBound(c.data(), j, 0.0);
  }
  const Eigen::Vector3d centre = LeavesCentre(in, leaves);
  for (auto& x : p->position_m) {
    const Eigen::Vector3d start(x[0], x[1], x[2]);
    const double reach = o.max_move_share * (start - centre).norm();
    for (int a = 0; a < 3; ++a) {
      problem->SetParameterLowerBound(x.data(), a, start[a] - reach);
      problem->SetParameterUpperBound(x.data(), a, start[a] + reach);
    }
  }
  // A spot's cone: from a half-space to about 2.6 degrees across, its blend Blender's range.
  for (auto& c : p->spot_cone) {
    problem->SetParameterLowerBound(c.data(), 0, 0.0);
    problem->SetParameterUpperBound(c.data(), 0, 0.999);
    problem->SetParameterLowerBound(c.data(), 1, 0.0);
    problem->SetParameterUpperBound(c.data(), 1, 1.0);
  }
}

}  // namespace

bool RefitIfCheaper(const ShadingFitInput& in, std::span<const size_t> leaves,
                    const ShadingFitOptions& o, std::vector<SceneLight> lights,
                    ShadingFitResult* fit) {
  ShadingFitInput tried = in;
  tried.lights = lights;
  ShadingFitResult r = FitLightsToShading(tried, leaves, o);
  if (!r.fitted || !(r.cost_after <= (1.0 - o.min_area_gain) * fit->cost_after)) return false;
  r.cost_before = fit->cost_before;
  r.cost_as_points = fit->cost_as_points;
  *fit = std::move(r);
  return true;
}

Eigen::Vector3d LeavesCentre(const ShadingFitInput& in, std::span<const size_t> leaves) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (size_t i : leaves) centre += in.position_m[i].cast<double>();
  return centre / static_cast<double>(std::max<size_t>(1, leaves.size()));
}

std::vector<size_t> ShadingLeaves(std::span<const uint16_t> leaf_material, size_t materials,
                                  const ShadingFitOptions& o) {
  std::vector<size_t> count(materials, 0);
  for (uint16_t m : leaf_material) {
    if (m != kNoMaterialIndex && m < materials) ++count[m];
  }
  std::vector<size_t> all;
  for (size_t i = 0; i < leaf_material.size(); ++i) {
    const uint16_t m = leaf_material[i];
    if (m != kNoMaterialIndex && m < materials && count[m] >= o.min_material_leaves)
      all.push_back(i);
  }
  const size_t stride = std::max<size_t>(1, (all.size() + o.max_leaves - 1) / o.max_leaves);
  std::vector<size_t> out;
  for (size_t k = 0; k < all.size(); k += stride) out.push_back(all[k]);
  return out;
}

ShadingFitResult FitLightsToShading(const ShadingFitInput& in, std::span<const size_t> leaves,
                                    const ShadingFitOptions& o) {
  ShadingFitResult out;
  out.lights.assign(in.lights.begin(), in.lights.end());
  out.leaves = leaves.size();
  ShadingParameters p = StartingParameters(in, leaves);
  if (leaves.empty() || p.position_m.empty()) return out;
  for (double* m : p.UnitBlocks()) {
    if (!(Eigen::Map<const Eigen::Vector3d>(m).norm() > 0.0)) return out;  // no way it shines
  }
  ceres::Problem problem;
  for (size_t i : leaves) {
    std::vector<double*> blocks = {p.coefficient[p.material_slot[in.leaf_material[i]]].data()};
    for (double* x : p.LightBlocks()) blocks.push_back(x);
    problem.AddResidualBlock(ShadingCost::Create(CostOfLeaf(in, p, i)),
                             new ceres::HuberLoss(o.huber_scale), blocks);
  }
  BoundParameters(in, leaves, o, &p, &problem);
  for (double* x : p.UnitBlocks()) problem.SetManifold(x, new ceres::SphereManifold<3>());
  // First the coefficients alone, for the starting lights' own best cost; then everything.
  for (double* x : p.LightBlocks()) problem.SetParameterBlockConstant(x);
  ceres::Solver::Summary before, after;
  ceres::Solve(o.solver.ToCeres(), &problem, &before);
  for (double* x : p.LightBlocks()) problem.SetParameterBlockVariable(x);
  ceres::Solve(o.solver.ToCeres(), &problem, &after);
  out.cost_before = before.final_cost;
  out.cost_after = after.final_cost;
  out.fitted = after.IsSolutionUsable() && after.final_cost < before.final_cost;
  if (!out.fitted) return out;
  for (size_t k = 0; k < out.lights.size(); ++k) {
    if (p.point_light[k] < 0) continue;
    const auto& x = p.position_m[p.point_light[k]];
    out.lights[k].position_m = Eigen::Vector3d(x[0], x[1], x[2]).cast<float>();
    if (p.area_light[k] >= 0) {
      const auto& m = p.emitter_normal[p.area_light[k]];
      out.lights[k].direction = Eigen::Vector3d(m[0], m[1], m[2]).normalized().cast<float>();
    }
    if (p.spot_light[k] >= 0) {
      const auto& a = p.spot_axis[p.spot_light[k]];
      const auto& c = p.spot_cone[p.spot_light[k]];
      out.lights[k].direction = Eigen::Vector3d(a[0], a[1], a[2]).normalized().cast<float>();
      out.lights[k].spot_cos_half_angle = static_cast<float>(c[0]);
      out.lights[k].spot_blend = static_cast<float>(c[1]);
    }
  }
  return out;
}

}  // namespace lumitree
