#include "scene/light_worth.h"

#include <ceres/loss_function.h>

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace lumitree {
namespace {

// The sample's Huber cost under the leaf's material with `lit`, the leaf's lights.
double SampleCost(const MaterialFitInput& in, const SceneMaterial& mat, size_t leaf,
                  const LightFieldSample& s, const std::vector<LitDirection>& lit,
                  double clip_level, const ceres::LossFunction& loss) {
  const Eigen::Vector3d n = in.NormalAt(leaf, s).cast<double>();
  const Eigen::Vector3d v = s.dir_to_camera().cast<double>();
  const double falloff =
      FixedLightsFalloff(mat.shape, n.data(), v.data(), lit, static_cast<double>(mat.exponent));
  const double ks[3] = {mat.specular_rgb[0], mat.specular_rgb[1], mat.specular_rgb[2]};
  Eigen::Vector3d r;
  CompressedResidual(s.rgb().cast<double>().eval(), in.background_rgb[leaf].cast<double>().eval(),
                     ks, falloff, r.data(), clip_level);
  return LossCost(r, loss);
}

}  // namespace

std::vector<HeldOutSample> HeldOutSamples(const LightField& lf, const MaterialFitInput& in,
                                          size_t light, std::span<const SceneMaterial> materials,
                                          std::span<const uint16_t> leaf_material,
                                          size_t max_samples) {
  std::vector<HeldOutSample> all;
  for (size_t i = 0; i < leaf_material.size(); ++i) {
    const uint16_t m = leaf_material[i];
    if (m == kNoMaterialIndex || !materials[m].specular()) continue;
    if (!(in.visible_lights[i] & (1u << light))) continue;
    for (const LightFieldSample& s : lf.SamplesOf(i)) {
      if (IsHeldOutView(s.view())) all.push_back({i, &s});
    }
  }
  const size_t stride = std::max<size_t>(1, all.size() / std::max<size_t>(1, max_samples));
  std::vector<HeldOutSample> out;
  for (size_t k = 0; k < all.size(); k += stride) out.push_back(all[k]);
  return out;
}

double HeldOutCost(const MaterialFitInput& in, std::span<const HeldOutSample> samples,
                   std::span<const SceneMaterial> materials,
                   std::span<const uint16_t> leaf_material, double clip_level, int except) {
  const ceres::HuberLoss loss(kSpecularHuberScale);
  double cost = 0.0;
  size_t lit_leaf = SIZE_MAX;  // the samples come leaf by leaf: each leaf's lights once
  std::vector<LitDirection> lit;
  for (const auto& [leaf, sample] : samples) {
    if (leaf != lit_leaf) {
      lit = LitDirections(in, leaf, except);
      lit_leaf = leaf;
    }
    cost += SampleCost(in, materials[leaf_material[leaf]], leaf, *sample, lit, clip_level, loss);
  }
  return cost;
}

namespace {

double HeldOutCostOfLeaves(const LightField& lf, const MaterialFitInput& in,
                           std::span<const size_t> leaves, const SceneMaterial& material,
                           double clip_level, const ceres::LossFunction& loss) {
  double cost = 0.0;
  for (size_t leaf : leaves) {
    const std::vector<LitDirection> lit = LitDirections(in, leaf);
    for (const LightFieldSample& s : lf.SamplesOf(leaf)) {
      if (IsHeldOutView(s.view())) cost += SampleCost(in, material, leaf, s, lit, clip_level, loss);
    }
  }
  return cost;
}

}  // namespace

double MaterialHeldOutCost(const LightField& lf, const MaterialFitInput& in,
                           std::span<const size_t> leaves, const SceneMaterial& material,
                           double clip_level) {
  return HeldOutCostOfLeaves(lf, in, leaves, material, clip_level,
                             ceres::HuberLoss(kSpecularHuberScale));
}

double MaterialHeldOutSquares(const LightField& lf, const MaterialFitInput& in,
                              std::span<const size_t> leaves, const SceneMaterial& material,
                              double clip_level) {
  return HeldOutCostOfLeaves(lf, in, leaves, material, clip_level, ceres::TrivialLoss());
}

LightWorth MeasureLightWorth(const LightField& lf, const MaterialFitInput& in, size_t light,
                             std::span<const SceneMaterial> materials,
                             std::span<const uint16_t> leaf_material, double clip_level,
                             size_t max_samples) {
  const auto picks = HeldOutSamples(lf, in, light, materials, leaf_material, max_samples);
  LightWorth w;
  w.samples = picks.size();
  w.cost_with = HeldOutCost(in, picks, materials, leaf_material, clip_level);
  w.cost_without =
      HeldOutCost(in, picks, materials, leaf_material, clip_level, static_cast<int>(light));
  return w;
}

}  // namespace lumitree
