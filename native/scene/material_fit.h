// One exponent and one specular colour per material, fitted jointly over all the samples of its
// leaves (README.md, "Methods", step 5) with the lights and normals held fixed: nonlinear least
// squares in Ceres with a Huber loss on log(1 + radiance) residuals (scene/specular_cost.h), the
// log-exponent bounded to [0, ln 10^4] and the colour to
// [0, 100]. The per-point lobes of the material's leaves give the start (median exponent and
// colour); a material none of whose leaves had a per-point lobe has no evidence of a highlight
// and stays diffuse, as does one whose fit does not lower the cost by kMinGain.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "appearance/global_appearance.h"
#include "appearance/normal_gradients.h"
#include "appearance/surfels.h"
#include "fit/bounds.h"
#include "fit/solver_options.h"
#include "lightfield/held_out_views.h"
#include "lightfield/light_field.h"
#include "scene/specular_cost.h"

namespace ceres {
class Problem;
}

namespace lumitree {

struct MaterialFitOptions {
  LobeShape shape = LobeShape::kGgx;  // Principled BSDF's; README.md, "Methods"
  // Also fitted with these shapes, in turn, each kept per material where the held-out views
  // prefer it (scene/global_fit_stages.h, FitMaterials); empty: `shape` alone.
  std::vector<LobeShape> alternatives = {LobeShape::kPhong, LobeShape::kMicrofacet};
  size_t max_samples = 20000;  // per material: all highlight candidates, then a stride of the rest
  size_t min_lobe_leaves = 3;  // leaves with a per-point lobe needed to try a fit
  SolverOptions solver{.max_iterations = 100, .threads = 1};  // one material per thread
  double clip_level = kNoClip;  // the sensor's, when the dataset declares one (fit/terms.h)
  double min_exponent = kMinMaterialExponent;  // broader: stays diffuse (fit/bounds.h)
};

inline constexpr double kMinGain = 0.05;  // relative cost reduction for a material to be specular

// Huber's threshold on the log(1 + radiance) residuals (scene/specular_cost.h), about 5%
// relative: a sample further off than this is a shadow edge, a neighbour's colour or an
// inter-reflection, not the lobe. The material fit and the light refinement both use it.
inline constexpr double kSpecularHuberScale = 0.05;

// The bounds of a specular lobe's parameters, in the material fit and the light refinement:
// log n in [0, ln 10^4], each colour channel in [0, 100]. Both blocks must be in the problem.
void BoundSpecularLobe(ceres::Problem* problem, SpecularParameters* lobe);

struct MaterialFitInput {
  std::span<const Eigen::Vector3f> position_m, normal, background_rgb;
  std::span<const uint8_t> visible_lights;
  std::span<const std::vector<PhongLobe>> per_point_lobes;
  std::span<const SceneLight> lights;
  // How each leaf's normal turns across its surfel, and the surfels that place each sample on
  // it: the sample costs then use the normal where the sample was seen, as the renderer does
  // (appearance/normal_gradients.h). Unset: every sample takes its leaf's normal.
  const NormalGradients* normal_gradients = nullptr;
  const Surfels* surfels = nullptr;

  // The unit normal, world frame, where `sample` of `leaf` was seen.
  Eigen::Vector3f NormalAt(size_t leaf, const LightFieldSample& sample) const {
    if (!normal_gradients || !surfels || leaf >= surfels->size()) return normal[leaf];
    return normal_gradients->NormalAt(leaf, normal[leaf], surfels->OffsetOf(leaf, sample.uv_m()));
  }
};

struct MaterialFitResult {
  SceneMaterial material;
  size_t samples = 0;
  double cost_before = 0.0, cost_after = 0.0;  // without the lobe / with it
  bool fitted = false;
};

// The samples a material's fit uses: every highlight candidate of its lit leaves (more than
// kCandidateExcess above the background), then an even stride of the others, `max_samples` in
// all; from the views that are not held out.
struct MaterialSample {
  size_t leaf;
  const LightFieldSample* sample;
};
std::vector<MaterialSample> PickMaterialSamples(const LightField& lf, const MaterialFitInput& in,
                                                std::span<const size_t> leaves, size_t max_samples);

// The lights leaf `leaf` sees, as it sees them; `except` (an index into in.lights) left out.
std::vector<LitDirection> LitDirections(const MaterialFitInput& in, size_t leaf, int except = -1);

MaterialFitResult FitMaterial(const LightField& lf, const MaterialFitInput& in,
                              std::span<const size_t> leaves, const Eigen::Vector3f& mean_rgb,
                              const MaterialFitOptions& options);

}  // namespace lumitree
