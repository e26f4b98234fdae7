// The cast's per-view work on a block of leaves at a time (native/README.md, "Rendering"): the
// surfels are kept one array per coordinate, and a block of 64 is taken into camera axes, bounded
// by the pixel boxes of their spheres, and tested exactly on the pixel centres of a 3 x 3 window,
// all in plain loops over the block that the compiler turns into vector instructions. Leaves
// whose box is larger take the renderer's scalar rasterisation.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <vector>

#include "appearance/model.h"
#include "render/view_geometry.h"

namespace lumitree {

// The leaves' surfels in world axes, one array per coordinate, with the rectangles already scaled
// by the render's splat scale: a block's per-view transform then runs on whole vector registers.
struct SurfelColumns {
  // The leaf's position (metres), its surfel's normal and tangent axes u and v, the rectangle's
  // bounds along u and v (metres), and the radius of the sphere about the position that holds
  // the rectangle.
  enum Column {
    kPx,
    kPy,
    kPz,
    kNx,
    kNy,
    kNz,
    kUx,
    kUy,
    kUz,
    kVx,
    kVy,
    kVz,
    kU0,
    kU1,
    kV0,
    kV1,
    kRadius,
    kCount
  };

  std::array<std::vector<float>, kCount> column;
  const float* operator()(Column c, size_t leaf) const { return column[c].data() + leaf; }
};

// One block of leaves in camera axes, and the pixel box each leaf's sphere may cover (empty, with
// col0 > col1, where it may cover none or reaches the near plane).
struct BlockInCamera {
  static constexpr size_t kLanes = 64;
  alignas(64) float centre[3][kLanes];
  alignas(64) float normal[3][kLanes];
  alignas(64) float u[3][kLanes];
  alignas(64) float v[3][kLanes];
  alignas(64) int col0[kLanes], col1[kLanes], row0[kLanes], row1[kLanes];
  // n . c, u . c, v . c (camera axes), and the affine functions n . ray, u . ray, v . ray of the
  // pixel (PixelAffine's a00, di, dj).
  alignas(64) float nc[kLanes], uc[kLanes], vc[kLanes];
  alignas(64) float ray_dot[3][3][kLanes];  // [n, u, v][a00, di, dj]
  // The exact test on each pixel centre of a kWindow x kWindow window at the box's corner, for a
  // lane whose box fits in it: bit w of window_hits is set where window pixel w (row-major) is
  // inside the box and its ray hits the rectangle, at planar depth window_t and tangent offset
  // window_u, window_v. Lanes with a larger box have window_fits false and take the scalar path.
  static constexpr int kWindow = 3;
  static constexpr int kWindowPixels = kWindow * kWindow;
  alignas(64) int window_fits[kLanes];
  alignas(64) int window_hits[kLanes];
  alignas(64) float window_t[kWindowPixels][kLanes];
  alignas(64) float window_u[kWindowPixels][kLanes];
  alignas(64) float window_v[kWindowPixels][kLanes];
};

// The columns of every leaf's surfel, its rectangle scaled by `scale` about the leaf's position,
// and the radius of the sphere about that position that covers it.
SurfelColumns ColumnsOf(const Model& model, float scale);

// The instruction sets the block pass is built for: the x86-64 baseline (SSE2, 4 lanes a vector),
// AVX2 (8) and x86-64-v4 (AVX-512, 16). Every build gives the same bits: each lane's operations
// are the same IEEE single-precision ones, and the render library does not contract
// multiplications and additions into FMA (-ffp-contract=off).
enum class LaneInstructions { kBaseline, kAvx2, kX8664V4 };
bool MachineRuns(LaneInstructions isa);
LaneInstructions WidestLaneInstructions();  // of those the machine runs

// Leaves l0 .. l0 + count (at most kLanes) into camera axes: their pixel boxes, dot products and
// window tests, with the widest instruction set the machine runs.
void ProjectBlock(const SurfelColumns& s, const CameraFrame& cf, size_t l0, size_t count,
                  BlockInCamera* b);
// The same with the given instruction set, which the machine must run (for the test that every
// build agrees).
void ProjectBlockWith(LaneInstructions isa, const SurfelColumns& s, const CameraFrame& cf,
                      size_t l0, size_t count, BlockInCamera* b);

}  // namespace lumitree
