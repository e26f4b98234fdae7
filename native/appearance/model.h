// A reconstructed model: per leaf a position and a background colour, plus the method's
// appearance parameters. The direction quadtrees are gone once a model is fitted (the thesis,
// §4.1.3), except for --method raw, which keeps them as the reference.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "appearance/appearance.h"
#include "appearance/background.h"
#include "appearance/model_terms.h"
#include "appearance/surfels.h"
#include "util/check.h"

namespace lumitree {

struct Model {
  Method method = Method::kDiffuse;
  BackgroundEstimator background_estimator = BackgroundEstimator::kMedianMad;
  double voxel_m = 0.0;
  int quadtree_edge = 0;
  uint64_t sample_count = 0;  // light-field samples the model was fitted from
  uint64_t raw_bytes = 0;     // file size of the raw model of the same light field
  ReconstructionTerms terms;  // what the reconstruction simulated, and why
  std::vector<Eigen::Vector3f> position_m;
  std::vector<Eigen::Vector3f> background_rgb;
  Surfels surfels;  // one per leaf
  std::unique_ptr<Appearance> appearance;

  size_t leaf_count() const { return position_m.size(); }
  // At the leaf's position.
  Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector3d& dir_to_camera_in_world) const {
    LUMITREE_DCHECK(leaf < leaf_count());
    return appearance->Radiance(leaf, background_rgb[leaf], dir_to_camera_in_world);
  }
  // Asks the cache for the leaf's background and surfel ahead of Radiance (Surfels::Prefetch).
  // The appearance's own tables are not asked for: a virtual call a pixel cost more than it
  // saved.
  void Prefetch(size_t leaf) const {
    __builtin_prefetch(&background_rgb[leaf]);
    surfels.Prefetch(leaf);
  }
  // The appearance at tangent offset `uv_m` on the leaf's surfel, without its colour term.
  Eigen::Vector3f AppearanceAt(size_t leaf, const Eigen::Vector2f& uv_m,
                               const Eigen::Vector3d& dir_to_camera_in_world) const {
    LUMITREE_DCHECK(leaf < leaf_count());
    return appearance->RadianceAt(leaf, background_rgb[leaf], dir_to_camera_in_world,
                                  surfels.OffsetOf(leaf, uv_m));
  }
  // At tangent offset `uv_m` on the leaf's surfel: the appearance there plus the surfel's colour
  // term.
  Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector2f& uv_m,
                           const Eigen::Vector3d& dir_to_camera_in_world) const {
    return AppearanceAt(leaf, uv_m, dir_to_camera_in_world) + surfels.ColourDetail(leaf, uv_m);
  }
};

// Bytes of the per-leaf data every model stores: position and background (6 x float32).
inline constexpr size_t kCommonBytesPerLeaf = 6 * sizeof(float);
// Bytes of a model file before the per-leaf data: the 32-byte header and the fixed fields of the
// payload (appearance/model_file.h).
inline constexpr size_t kModelFixedBytes =
    32 + 2 * sizeof(uint32_t) + sizeof(double) + 3 * sizeof(uint64_t);

}  // namespace lumitree
