#include "scene/light_refine.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace lumitree {
namespace {

// The size starts here, not at 0: on the flat top (theta <= beta) every derivative is 0, and at
// beta = 0 exactly the lobe is the point light's, which has no derivative in the size.
constexpr double kStartAngularRadiusRad = 0.01;

}  // namespace

namespace {

// The light's parameters: position (point, area) or direction (directional), and its size, a
// radius in metres or an angular radius in radians; a light without a size starts at a small
// disc.
struct LightParameters {
  double x[3];
  double size[1];
};

LightParameters StartingPoint(const SceneLight& start, double distance_m) {
  const bool located = start.has_position();
  LightParameters p;
  for (int c = 0; c < 3; ++c) p.x[c] = located ? start.position_m[c] : start.direction[c];
  if (located) {
    p.size[0] =
        start.radius_m > 0.0f ? start.radius_m : std::sin(kStartAngularRadiusRad) * distance_m;
  } else {
    p.size[0] = start.angular_radius_rad > 0.0f ? start.angular_radius_rad : kStartAngularRadiusRad;
  }
  return p;
}

// One residual block per picked sample of material m's leaves that see the light; returns the
// number of samples. `lobe` is the material's own parameters.
size_t AddMaterialSamples(const LightField& lf, const MaterialFitInput& in, size_t light,
                          const RefineMaterial& material, const LightRefineOptions& o,
                          LightParameters* p, SpecularParameters* lobe, ceres::Problem* problem) {
  const SceneMaterial& mat = material.material;
  *lobe = SpecularParameters::From(mat);
  std::vector<size_t> lit;
  for (size_t i : material.leaves) {
    if (in.visible_lights[i] & (1u << light)) lit.push_back(i);
  }
  const std::vector<MaterialSample> picks = PickMaterialSamples(lf, in, lit, o.max_samples);
  for (const MaterialSample& s : picks) {
    problem->AddResidualBlock(
        LightSampleCost::Create(mat.shape, in.lights[light], in.position_m[s.leaf].cast<double>(),
                                in.NormalAt(s.leaf, *s.sample).cast<double>(),
                                LitDirections(in, s.leaf, static_cast<int>(light)),
                                s.sample->dir_to_camera().cast<double>(),
                                in.background_rgb[s.leaf].cast<double>(),
                                s.sample->rgb().cast<double>(), o.clip_level),
        new ceres::HuberLoss(kSpecularHuberScale), p->x, p->size, lobe->log_exponent, lobe->rgb);
  }
  if (!picks.empty()) BoundSpecularLobe(problem, lobe);
  return picks.size();
}

// A point or area light moves at most a share of its distance and grows at most that far; a
// direction stays a unit vector and its disc below 29 deg, beyond which it is no longer a light's
// disc.
void BoundLight(bool located, double distance_m, const LightRefineOptions& o, LightParameters* p,
                ceres::Problem* problem) {
  if (located) {
    const double reach = o.max_move_share * distance_m;
    for (int c = 0; c < 3; ++c) {
      problem->SetParameterLowerBound(p->x, c, p->x[c] - reach);
      problem->SetParameterUpperBound(p->x, c, p->x[c] + reach);
    }
    problem->SetParameterUpperBound(p->size, 0, reach);
  } else {
    problem->SetManifold(p->x, new ceres::SphereManifold<3>());
    problem->SetParameterUpperBound(p->size, 0, 0.5);
  }
  problem->SetParameterLowerBound(p->size, 0, 0.0);
}

bool AllFinite(const LightParameters& p, const std::vector<SpecularParameters>& lobes) {
  bool finite = std::isfinite(p.x[0]) && std::isfinite(p.x[1]) && std::isfinite(p.x[2]) &&
                std::isfinite(p.size[0]);
  for (const SpecularParameters& l : lobes) finite = finite && l.AllFinite();
  return finite;
}

}  // namespace

LightRefineResult RefineLight(const LightField& lf, const MaterialFitInput& in, size_t light,
                              std::span<const RefineMaterial> materials,
                              const Eigen::AlignedBox3d& scene, const LightRefineOptions& o) {
  LightRefineResult out;
  out.light = in.lights[light];
  for (const RefineMaterial& m : materials) out.materials.push_back(m.material);
  const SceneLight& start = in.lights[light];
  const bool located = start.has_position();
  const double distance_m =
      located ? (start.position_m.cast<double>() - scene.center()).norm() : 0.0;
  LightParameters p = StartingPoint(start, distance_m);
  std::vector<SpecularParameters> lobe(materials.size());  // per material
  ceres::Problem problem;
  for (size_t m = 0; m < materials.size(); ++m)
    out.samples += AddMaterialSamples(lf, in, light, materials[m], o, &p, &lobe[m], &problem);
  if (out.samples == 0) return out;
  BoundLight(located, distance_m, o, &p, &problem);
  ceres::Solver::Summary summary;
  ceres::Solve(o.solver.ToCeres(), &problem, &summary);
  out.cost_before = summary.initial_cost;
  out.cost_after = summary.final_cost;
  if (!AllFinite(p, lobe) || !std::isfinite(summary.final_cost) || !summary.IsSolutionUsable() ||
      !(summary.final_cost < summary.initial_cost))
    return out;
  out.refined = true;
  if (located) {
    out.light.position_m = Eigen::Vector3f(p.x[0], p.x[1], p.x[2]);
    out.light.radius_m = static_cast<float>(p.size[0]);
  } else {
    out.light.direction = Eigen::Vector3d(p.x[0], p.x[1], p.x[2]).normalized().cast<float>();
    out.light.angular_radius_rad = static_cast<float>(p.size[0]);
  }
  for (size_t m = 0; m < materials.size(); ++m) lobe[m].WriteTo(&out.materials[m]);
  return out;
}

}  // namespace lumitree
