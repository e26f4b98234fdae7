#include "render/surfel_lanes.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/check.h"

namespace lumitree {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// out = rotation * (x, y, z) [+ translation], for `count` lanes. Plain loops over arrays, which
// the compiler turns into vector instructions.
[[gnu::always_inline]] inline void RotateLanes(
    const Eigen::Matrix3f& r, const float* x, const float* y, const float* z, size_t count,
    float (*out)[BlockInCamera::kLanes],
    const Eigen::Vector3f& translation = Eigen::Vector3f::Zero()) {
  for (size_t row = 0; row < 3; ++row) {
    const float r0 = r(row, 0), r1 = r(row, 1), r2 = r(row, 2), t = translation(row);
    float* o = out[row];
    for (size_t k = 0; k < count; ++k) o[k] = r0 * x[k] + r1 * y[k] + r2 * z[k] + t;
  }
}

// SphereBox for every lane; a plain loop, so that it runs on vector registers.
[[gnu::always_inline]] inline void SphereBoxes(const float* radius_m, size_t count,
                                               const CameraFrame& cf, BlockInCamera* b) {
  for (size_t k = 0; k < count; ++k) {
    PixelBox box;
    SphereBox(b->centre[0][k], b->centre[1][k], b->centre[2][k], radius_m[k], cf, &box);
    b->col0[k] = box.col0;
    b->col1[k] = box.col1;
    b->row0[k] = box.row0;
    b->row1[k] = box.row1;
  }
}

// Per lane, the dot products of one axis (x, y, z) with the centre c, and with the ray of pixel
// (i, j) as an affine function of i and j (PixelAffine's a00, di, dj).
[[gnu::always_inline]] inline void DotLane(const CameraFrame& cf, size_t count,
                                           const float* __restrict x, const float* __restrict y,
                                           const float* __restrict z, const float* __restrict cx,
                                           const float* __restrict cy, const float* __restrict cz,
                                           float* __restrict dot_c, float* __restrict a00,
                                           float* __restrict di, float* __restrict dj) {
  const float rx = cf.ray00.x(), ry = cf.ray00.y(), rz = cf.ray00.z();
  for (size_t k = 0; k < count; ++k) {
    dot_c[k] = x[k] * cx[k] + y[k] * cy[k] + z[k] * cz[k];
    a00[k] = x[k] * rx + y[k] * ry + z[k] * rz;
    di[k] = x[k] * cf.inv_fx;
    dj[k] = -y[k] * cf.inv_fy;
  }
}

// DotLane for the normal and both tangent axes.
[[gnu::always_inline]] inline void DotLanes(const CameraFrame& cf, size_t count, BlockInCamera* b) {
  const float(*c)[BlockInCamera::kLanes] = b->centre;
  const float(*axes[3])[BlockInCamera::kLanes] = {b->normal, b->u, b->v};
  float* dot_c[3] = {b->nc, b->uc, b->vc};
  for (size_t q = 0; q < 3; ++q) {
    DotLane(cf, count, axes[q][0], axes[q][1], axes[q][2], c[0], c[1], c[2], dot_c[q],
            b->ray_dot[q][0], b->ray_dot[q][1], b->ray_dot[q][2]);
  }
  // A plane through the eye (n . c = 0) is seen edge-on: nothing to draw.
  for (size_t k = 0; k < count; ++k) b->col1[k] = std::abs(b->nc[k]) > 0.0f ? b->col1[k] : -1;
}

// The exact ray-rectangle test of CastLeaf, on every pixel of each small-box lane's window at
// once: every operation is the scalar path's, in its order, so both give the same bits.
[[gnu::always_inline]] inline void WindowLanes(const SurfelColumns& s, size_t l0, size_t count,
                                               BlockInCamera* b) {
  using C = SurfelColumns;
  using B = BlockInCamera;
  const float* __restrict e0 = s(C::kU0, l0);
  const float* __restrict e1 = s(C::kU1, l0);
  const float* __restrict e2 = s(C::kV0, l0);
  const float* __restrict e3 = s(C::kV1, l0);
  for (size_t k = 0; k < count; ++k) {
    b->window_fits[k] = (b->col0[k] <= b->col1[k]) & (b->row0[k] <= b->row1[k]) &
                        (b->col1[k] - b->col0[k] < B::kWindow) &
                        (b->row1[k] - b->row0[k] < B::kWindow);
    b->window_hits[k] = 0;
  }
  for (int w = 0; w < B::kWindowPixels; ++w) {
    const int di = w % B::kWindow, dj = w / B::kWindow;
    for (size_t k = 0; k < count; ++k) {
      const int i = b->col0[k] + di, j = b->row0[k] + dj;
      const float fi = static_cast<float>(i), fj = static_cast<float>(j);
      const float along = b->ray_dot[0][0][k] + fi * b->ray_dot[0][1][k] + fj * b->ray_dot[0][2][k];
      const bool oblique = std::abs(along) > 1e-7f;  // else the ray runs along the plane
      const float t = b->nc[k] / (oblique ? along : 1.0f);
      const float au = b->ray_dot[1][0][k] + fi * b->ray_dot[1][1][k] + fj * b->ray_dot[1][2][k];
      const float av = b->ray_dot[2][0][k] + fi * b->ray_dot[2][1][k] + fj * b->ray_dot[2][2][k];
      const float u = t * au - b->uc[k], v = t * av - b->vc[k];
      // & rather than &&: every term is computed anyway, and branches would keep it scalar.
      const bool hit = (b->window_fits[k] != 0) & (i <= b->col1[k]) & (j <= b->row1[k]) & oblique &
                       (t > kNearM) & (t < kInf) & (u >= e0[k]) & (u <= e1[k]) & (v >= e2[k]) &
                       (v <= e3[k]);
      b->window_hits[k] |= static_cast<int>(hit) << w;
      b->window_t[w][k] = t;
      b->window_u[w][k] = u;
      b->window_v[w][k] = v;
    }
  }
}

// The whole block pass, inlined into each instruction set's build below (always_inline: a call
// would run the baseline's code).
[[gnu::always_inline]] inline void ProjectBlockLanes(const SurfelColumns& s, const CameraFrame& cf,
                                                     size_t l0, size_t count, BlockInCamera* b) {
  using C = SurfelColumns;
  RotateLanes(cf.rotation, s(C::kPx, l0), s(C::kPy, l0), s(C::kPz, l0), count, b->centre,
              cf.translation);
  SphereBoxes(s(C::kRadius, l0), count, cf, b);
  RotateLanes(cf.rotation, s(C::kNx, l0), s(C::kNy, l0), s(C::kNz, l0), count, b->normal);
  RotateLanes(cf.rotation, s(C::kUx, l0), s(C::kUy, l0), s(C::kUz, l0), count, b->u);
  RotateLanes(cf.rotation, s(C::kVx, l0), s(C::kVy, l0), s(C::kVz, l0), count, b->v);
  DotLanes(cf, count, b);
  WindowLanes(s, l0, count, b);
}

void ProjectBlockBaseline(const SurfelColumns& s, const CameraFrame& cf, size_t l0, size_t count,
                          BlockInCamera* b) {
  ProjectBlockLanes(s, cf, l0, count, b);
}

__attribute__((target("avx2"))) void ProjectBlockAvx2(const SurfelColumns& s, const CameraFrame& cf,
                                                      size_t l0, size_t count, BlockInCamera* b) {
  ProjectBlockLanes(s, cf, l0, count, b);
}

__attribute__((target("arch=x86-64-v4"))) void ProjectBlockX8664V4(const SurfelColumns& s,
                                                                   const CameraFrame& cf, size_t l0,
                                                                   size_t count, BlockInCamera* b) {
  ProjectBlockLanes(s, cf, l0, count, b);
}

using ProjectBlockFn = void (*)(const SurfelColumns&, const CameraFrame&, size_t, size_t,
                                BlockInCamera*);

ProjectBlockFn BuildFor(LaneInstructions isa) {
  switch (isa) {
    case LaneInstructions::kX8664V4:
      return ProjectBlockX8664V4;
    case LaneInstructions::kAvx2:
      return ProjectBlockAvx2;
    case LaneInstructions::kBaseline:
      break;
  }
  return ProjectBlockBaseline;
}

}  // namespace

bool MachineRuns(LaneInstructions isa) {
  switch (isa) {
    case LaneInstructions::kX8664V4:
      return __builtin_cpu_supports("x86-64-v4");
    case LaneInstructions::kAvx2:
      return __builtin_cpu_supports("avx2");
    case LaneInstructions::kBaseline:
      break;
  }
  return true;
}

LaneInstructions WidestLaneInstructions() {
  for (LaneInstructions isa : {LaneInstructions::kX8664V4, LaneInstructions::kAvx2}) {
    if (MachineRuns(isa)) return isa;
  }
  return LaneInstructions::kBaseline;
}

void ProjectBlock(const SurfelColumns& s, const CameraFrame& cf, size_t l0, size_t count,
                  BlockInCamera* b) {
  static const ProjectBlockFn widest = BuildFor(WidestLaneInstructions());
  widest(s, cf, l0, count, b);
}

void ProjectBlockWith(LaneInstructions isa, const SurfelColumns& s, const CameraFrame& cf,
                      size_t l0, size_t count, BlockInCamera* b) {
  LUMITREE_CHECK(MachineRuns(isa));
  BuildFor(isa)(s, cf, l0, count, b);
}

SurfelColumns ColumnsOf(const Model& model, float scale) {
  using C = SurfelColumns;
  SurfelColumns s;
  for (auto& c : s.column) c.resize(model.leaf_count());
  const auto put = [&](C::Column c0, size_t l, const Eigen::Vector3f& x) {
    for (int i = 0; i < 3; ++i) s.column[c0 + i][l] = x(i);
  };
  for (size_t l = 0; l < model.leaf_count(); ++l) {
    put(C::kPx, l, model.position_m[l]);
    put(C::kNx, l, model.surfels.normal(l));
    put(C::kUx, l, model.surfels.basis(l).u);
    put(C::kVx, l, model.surfels.basis(l).v);
    for (int i = 0; i < 4; ++i) s.column[C::kU0 + i][l] = scale * model.surfels.extent_m(l)(i);
    s.column[C::kRadius][l] = scale * model.surfels.DiscRadius(l);
  }
  return s;
}

}  // namespace lumitree
