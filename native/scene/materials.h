// Materials without `truth` (README.md, "Methods", step 3), in the spirit of Lensch et al. 2003:
// leaves that touch (26-neighbours in the octree) and whose diffuse colours agree are one material,
// by union-find. Colours agree when their chromaticities (r, g, b over r + g + b) differ by at most
// `max_chroma_l1` and their brightnesses by at most a factor `max_brightness_ratio`. Shading
// changes brightness smoothly over a surface, so neighbours agree and the whole surface joins up;
// at the edge of an object its colour jumps, and the union stops.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "appearance/global_appearance.h"
#include "lightfield/octree.h"

namespace lumitree {

struct MaterialOptions {
  double max_chroma_l1 = 0.12;
  double max_brightness_ratio = 1.6;
  double min_brightness = 2e-3;  // darker leaves have no reliable chromaticity: no material
  size_t min_leaves = 30;        // smaller clusters are no material
};

// The global model's "no material" (one constant for the clustering and the model file).
inline constexpr uint16_t kNoMaterialIndex = GlobalAppearance::kNoMaterial;

struct MaterialClusters {
  std::vector<uint16_t> leaf_material;    // index, or kNoMaterialIndex
  std::vector<Eigen::Vector3f> mean_rgb;  // per material
  std::vector<size_t> leaves;             // per material
};

MaterialClusters ClusterMaterials(const Octree& octree,
                                  std::span<const Eigen::Vector3f> diffuse_rgb,
                                  const MaterialOptions& options);

}  // namespace lumitree
