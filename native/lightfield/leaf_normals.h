// Surface normals per leaf (README.md, "Methods", step 1; the thesis's chapter 5 first proposal
// needs them): a plane fitted to the leaf positions around each leaf, oriented towards the cameras
// that saw it. The octree's own leaf keys give the neighbourhood, so no other spatial index is
// built.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "lightfield/octree.h"

namespace lumitree {

struct LightField;

struct NormalOptions {
  // Neighbours are the leaves within this many cells along each axis (2: a 5 x 5 x 5 block).
  int radius_cells = 2;
  // Fewer leaves than this (the leaf included) give no plane: the normal falls back.
  int min_leaves = 5;
  int threads = 0;
};

enum class NormalSource : uint8_t {
  kPlane = 0,     // the plane fit
  kViewFallback,  // too few or collinear neighbours: the mean direction towards the cameras
};

struct LeafNormals {
  std::vector<Eigen::Vector3f> normal;  // unit, world frame, on the cameras' side
  std::vector<NormalSource> source;
  size_t fallbacks = 0;
};

// `towards_cameras[i]`: the sum of leaf i's samples' unit directions towards their cameras (not
// normalised; only its direction is used). Positions are the leaves' mean points in metres.
LeafNormals EstimateLeafNormals(const Octree& octree,
                                std::span<const Eigen::Vector3f> leaf_position_m,
                                std::span<const Eigen::Vector3f> towards_cameras,
                                const NormalOptions& options);

// The same, with the directions the build summed (LightField::leaf_towards_cameras) or, for a
// light field made without them, taken from its samples.
LeafNormals EstimateLeafNormals(const LightField& light_field, const NormalOptions& options);

}  // namespace lumitree
