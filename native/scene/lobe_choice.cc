#include "scene/lobe_choice.h"

#include <ceres/loss_function.h>

#include <array>

#include "scene/materials.h"
#include "util/parallel.h"

namespace lumitree {
namespace {

// A leaf's held-out samples and their costs under each source, in single precision: a leaf's
// few held-out samples need no more, and a table of them is kept for every leaf.
struct LeafCost {
  uint32_t samples = 0;
  std::array<float, 3> cost{};  // indexed by LobeSource
};

LeafCost CostOfLeaf(const LightField& lf, const LobeChoiceInput& in, size_t leaf,
                    const ceres::LossFunction& loss) {
  uint32_t samples = 0;
  std::array<double, 3> cost{};
  const uint16_t m = in.leaf_material[leaf];
  const SceneMaterial* mat =
      m != kNoMaterialIndex && in.materials[m].specular() ? &in.materials[m] : nullptr;
  const Eigen::Vector3f bg = in.judge.background_rgb[leaf];
  const Eigen::Vector3d bg_d = bg.cast<double>();
  const std::vector<LitDirection> lit =
      mat ? LitDirections(in.scene, leaf) : std::vector<LitDirection>{};
  for (const LightFieldSample& s : lf.SamplesOf(leaf)) {
    if (!IsHeldOutView(s.view())) continue;
    ++samples;
    const Eigen::Vector3d obs = s.rgb().cast<double>();
    const Eigen::Vector3d v = s.dir_to_camera().cast<double>();
    cost[size_t(LobeSource::kNone)] +=
        LossCost(CompressedResidualOf(obs, bg_d, Eigen::Vector3d::Zero(), in.clip_level), loss);
    const Eigen::Vector3d per_point =
        (in.judge.appearance->Radiance(leaf, bg, v) - bg).cast<double>();
    cost[size_t(LobeSource::kPerPoint)] +=
        LossCost(CompressedResidualOf(obs, bg_d, per_point, in.clip_level), loss);
    if (!mat) continue;
    const Eigen::Vector3d n = in.scene.NormalAt(leaf, s).cast<double>();
    const double falloff =
        FixedLightsFalloff(mat->shape, n.data(), v.data(), lit, static_cast<double>(mat->exponent));
    cost[size_t(LobeSource::kScene)] +=
        LossCost(CompressedResidualOf(
                     obs, bg_d, (mat->specular_rgb.cast<double>() * falloff).eval(), in.clip_level),
                 loss);
  }
  LeafCost c;
  c.samples = samples;
  for (size_t k = 0; k < cost.size(); ++k) c.cost[k] = static_cast<float>(cost[k]);
  return c;
}

void Choose(LobeChoice* c) {
  const LobeSource without_views = c->scene_specular ? LobeSource::kScene : LobeSource::kPerPoint;
  if (c->samples == 0) {
    c->chosen = without_views;
    return;
  }
  c->chosen = LobeSource::kNone;
  double best = c->cost_none;
  if (c->scene_specular && c->cost_scene < best) {
    c->chosen = LobeSource::kScene;
    best = c->cost_scene;
  }
  if (c->cost_per_point < best) c->chosen = LobeSource::kPerPoint;
}

}  // namespace

const char* LobeSourceName(LobeSource source) {
  switch (source) {
    case LobeSource::kNone:
      return "none";
    case LobeSource::kPerPoint:
      return "per_point";
    case LobeSource::kScene:
      return "scene";
  }
  return "?";
}

Result<std::vector<LobeChoice>> ChooseLobes(const LightField& lf, const LobeChoiceInput& in) {
  std::vector<LeafCost> leaf_cost(lf.leaf_count());
  const ceres::HuberLoss loss(kSpecularHuberScale);
  const Status read = lf.ForEachLeafRange([&](size_t begin, size_t end) {
    ParallelFor(end - begin, in.threads,
                [&](size_t k) { leaf_cost[begin + k] = CostOfLeaf(lf, in, begin + k, loss); });
  });
  if (!read.ok()) return read;
  std::vector<LobeChoice> out(in.materials.size() + 1);
  for (size_t m = 0; m < in.materials.size(); ++m)
    out[m].scene_specular = in.materials[m].specular();
  // Summed in leaf order, so that the choice is the same for any thread count.
  for (size_t i = 0; i < leaf_cost.size(); ++i) {
    const uint16_t m = in.leaf_material[i];
    LobeChoice& c = out[m == kNoMaterialIndex ? in.materials.size() : m];
    ++c.leaves;
    c.samples += leaf_cost[i].samples;
    c.cost_none += leaf_cost[i].cost[size_t(LobeSource::kNone)];
    c.cost_per_point += leaf_cost[i].cost[size_t(LobeSource::kPerPoint)];
    c.cost_scene += leaf_cost[i].cost[size_t(LobeSource::kScene)];
  }
  for (LobeChoice& c : out) Choose(&c);
  return out;
}

}  // namespace lumitree
