// New views from a model (DESIGN section 3, `lumitree render`): every leaf is splatted as a
// square of its voxel's projected size into a z-buffer, the nearest leaf at each pixel is shaded
// by its appearance model for the direction towards the camera, and pinholes are filled.
#pragma once

#include <vector>

#include "appearance/model.h"
#include "geometry/camera.h"
#include "io/image_write.h"

namespace lumitree {

struct RenderOptions {
  int threads = 0;
  // Splat half-width = splat_scale * voxel_m * focal_px / depth_m / 2 (1: the voxel's footprint).
  double splat_scale = 1.0;
  bool fill_pinholes = true;

  Status Check() const;
};

struct RenderedView {
  RgbaImage image;              // linear RGB, alpha 1 where a leaf is visible, else 0
  std::vector<float> depth_m;   // planar depth of the visible leaf, +Inf where none
};

// Deterministic: every pixel keeps the nearest leaf, ties going to the lower leaf index, for any
// thread count.
RenderedView RenderView(const Model& model, const PinholeCamera& camera,
                        const RenderOptions& options);

}  // namespace lumitree
