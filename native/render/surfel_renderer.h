// New views from a model (native/README.md, "Rendering"): each pixel centre's ray is intersected
// with the surfels of the leaves whose covered rectangle it may cross (lightfield/leaf_surface.h);
// the nearest hit wins, and the leaf's appearance is evaluated at that hit, on the surfel's colour
// term, for that pixel's own direction towards the camera. Pixels no surfel covers but that are
// mostly surrounded by surface (pinholes) take the nearest neighbouring hit's leaf.
#pragma once

#include <memory>
#include <vector>

#include "appearance/model.h"
#include "geometry/camera.h"
#include "io/image_write.h"

namespace lumitree {

struct RenderOptions {
  int threads = 0;
  // Scales each surfel's covered rectangle about the leaf's position (1: as fitted).
  double splat_scale = 1.0;
  bool fill_pinholes = true;

  Status Check() const;
};

struct RenderedView {
  RgbaImage image;             // linear RGB, alpha 1 where a leaf is visible, else 0
  std::vector<float> depth_m;  // planar depth of the visible hit, +Inf where none
  std::vector<uint32_t> leaf;  // the visible leaf, kNoLeaf where none
  static constexpr uint32_t kNoLeaf = 0xffffffffu;
};

// Renders views of one model. The constructor bounds each leaf's surfel by a sphere and each run
// of kLeavesPerBlock consecutive leaves (octree order, so spatially compact) by one, which lets a
// view skip what cannot cover a pixel centre; the buffers are kept from view to view. Not for
// concurrent Render calls: each call uses every thread itself.
class SurfelRenderer {
 public:
  static constexpr size_t kLeavesPerBlock = 64;

  SurfelRenderer(const Model& model, const RenderOptions& options);
  ~SurfelRenderer();
  SurfelRenderer(const SurfelRenderer&) = delete;
  SurfelRenderer& operator=(const SurfelRenderer&) = delete;

  // Deterministic: every pixel keeps the nearest hit, ties going to the lower leaf index, for any
  // thread count.
  RenderedView Render(const PinholeCamera& camera);

 private:
  struct Scratch;
  const Model& model_;
  RenderOptions options_;
  std::vector<Eigen::Vector4f> block_sphere_m_;  // centre xyz, radius; world frame
  std::unique_ptr<Scratch> scratch_;
};

// One view: a SurfelRenderer made for it.
RenderedView RenderView(const Model& model, const PinholeCamera& camera,
                        const RenderOptions& options);

}  // namespace lumitree
