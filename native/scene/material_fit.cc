#include "scene/material_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "fit/bounds.h"
#include "scene/specular_cost.h"

namespace lumitree {
namespace {

// A sample this far above its background is a highlight candidate: always kept.
constexpr double kCandidateExcess = 0.02;

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

void BoundSpecularLobe(ceres::Problem* problem, SpecularParameters* lobe) {
  problem->SetParameterLowerBound(lobe->log_exponent, 0, std::log(kMinExponent));
  problem->SetParameterUpperBound(lobe->log_exponent, 0, std::log(kMaxMaterialExponent));
  for (int c = 0; c < 3; ++c) {
    problem->SetParameterLowerBound(lobe->rgb, c, 0.0);
    problem->SetParameterUpperBound(lobe->rgb, c, kMaxSpecularRgb);
  }
}

std::vector<MaterialSample> PickMaterialSamples(const LightField& lf, const MaterialFitInput& in,
                                                std::span<const size_t> leaves,
                                                size_t max_samples) {
  std::vector<MaterialSample> candidates, others;
  for (size_t i : leaves) {
    if (in.visible_lights[i] == 0) continue;
    for (const LightFieldSample& s : lf.SamplesOf(i)) {
      if (IsHeldOutView(s.view())) continue;
      const double excess = (s.rgb() - in.background_rgb[i]).maxCoeff();
      (excess > kCandidateExcess ? candidates : others).push_back({i, &s});
    }
  }
  std::vector<MaterialSample> picks = candidates;
  if (picks.size() > max_samples) {
    std::vector<MaterialSample> thinned;
    for (size_t k = 0; k < max_samples; ++k)
      thinned.push_back(picks[k * picks.size() / max_samples]);
    picks = std::move(thinned);
  }
  const size_t room = max_samples > picks.size() ? max_samples - picks.size() : 0;
  const size_t stride = others.empty() || room == 0 ? 0 : std::max<size_t>(1, others.size() / room);
  for (size_t k = 0; stride && k < others.size(); k += stride) picks.push_back(others[k]);
  return picks;
}

std::vector<LitDirection> LitDirections(const MaterialFitInput& in, size_t leaf, int except) {
  std::vector<LitDirection> out;
  for (size_t k = 0; k < in.lights.size(); ++k) {
    if (static_cast<int>(k) == except || !(in.visible_lights[leaf] & (1u << k))) continue;
    const Eigen::Vector3f p = in.position_m[leaf];
    out.push_back({in.lights[k].DirectionFrom(p).cast<double>(), in.lights[k].AngularRadiusFrom(p),
                   in.lights[k].EmissionCosineTowards(p), in.lights[k].SpotShareTowards(p)});
  }
  return out;
}

namespace {

// The starting lobe: the medians of the per-point lobes' log exponents and colours over the
// material's leaves; nothing with fewer than min_lobe_leaves leaves that have a lobe.
std::optional<SpecularParameters> StartingLobe(const MaterialFitInput& in,
                                               std::span<const size_t> leaves,
                                               const MaterialFitOptions& o) {
  std::vector<double> exponents, colours[3];
  size_t lobe_leaves = 0;
  for (size_t i : leaves) {
    if (in.per_point_lobes[i].empty()) continue;
    ++lobe_leaves;
    for (const PhongLobe& l : in.per_point_lobes[i]) {
      exponents.push_back(std::log(std::max(1.0f, l.exponent)));
      for (int c = 0; c < 3; ++c) colours[c].push_back(std::max(0.0f, l.rgb[c]));
    }
  }
  if (lobe_leaves < o.min_lobe_leaves) return std::nullopt;  // no evidence of a highlight
  double log_n = Median(exponents);
  if (UsesHalfVector(o.shape)) log_n += std::log(4.0);  // Blinn's n ~ 4 x Phong's
  return SpecularParameters{{log_n}, {Median(colours[0]), Median(colours[1]), Median(colours[2])}};
}

// One residual block per picked sample; returns the cost of the same samples without a lobe,
// under the same loss, which a fitted lobe must beat by kMinGain.
double AddSampleResiduals(const MaterialFitInput& in, std::span<const MaterialSample> picks,
                          const MaterialFitOptions& o, SpecularParameters* lobe,
                          ceres::Problem* problem) {
  double cost_without = 0.0;
  ceres::HuberLoss without_loss(kSpecularHuberScale);
  const double no_colour[3] = {0.0, 0.0, 0.0};
  for (const MaterialSample& p : picks) {
    const Eigen::Vector3d bg = in.background_rgb[p.leaf].cast<double>();
    const Eigen::Vector3d obs = p.sample->rgb().cast<double>();
    Eigen::Vector3d without;  // the residual with no lobe
    CompressedResidual(obs, bg, no_colour, 0.0, without.data(), o.clip_level);
    double rho[3];
    without_loss.Evaluate(without.squaredNorm(), rho);
    cost_without += 0.5 * rho[0];
    problem->AddResidualBlock(
        SpecularSampleCost::Create(o.shape, in.NormalAt(p.leaf, *p.sample).cast<double>(),
                                   LitDirections(in, p.leaf),
                                   p.sample->dir_to_camera().cast<double>(), bg, obs, o.clip_level),
        new ceres::HuberLoss(kSpecularHuberScale), lobe->log_exponent, lobe->rgb);
  }
  return cost_without;
}

}  // namespace

MaterialFitResult FitMaterial(const LightField& lf, const MaterialFitInput& in,
                              std::span<const size_t> leaves, const Eigen::Vector3f& mean_rgb,
                              const MaterialFitOptions& o) {
  MaterialFitResult out;
  out.material.shape = o.shape;
  out.material.diffuse_rgb = mean_rgb;
  const auto start = StartingLobe(in, leaves, o);
  if (!start) return out;
  SpecularParameters lobe = *start;
  const std::vector<MaterialSample> picks = PickMaterialSamples(lf, in, leaves, o.max_samples);
  if (picks.empty()) return out;
  ceres::Problem problem;
  const double cost_without = AddSampleResiduals(in, picks, o, &lobe, &problem);
  BoundSpecularLobe(&problem, &lobe);
  lobe.log_exponent[0] =
      std::clamp(lobe.log_exponent[0], std::log(kMinExponent), std::log(kMaxMaterialExponent));
  ceres::Solver::Summary summary;
  ceres::Solve(o.solver.ToCeres(), &problem, &summary);
  out.samples = picks.size();
  out.cost_before = cost_without;
  out.cost_after = summary.final_cost;
  const bool finite = lobe.AllFinite() && std::isfinite(summary.final_cost);
  if (!finite || !summary.IsSolutionUsable() ||
      summary.final_cost > (1.0 - kMinGain) * cost_without ||
      PhongEquivalentExponent(o.shape, std::exp(lobe.log_exponent[0])) < o.min_exponent) {
    return out;  // stays diffuse
  }
  out.fitted = true;
  lobe.WriteTo(&out.material);
  return out;
}

}  // namespace lumitree
