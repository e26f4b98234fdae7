// A view's camera in single precision and the pixel geometry the cast needs (native/README.md,
// "Rendering"): the ray through a pixel centre, dot products with it as affine functions of the
// pixel, and the pixel centres a sphere's projection may cover.
#pragma once

#include <Eigen/Core>
#include <algorithm>

#include "geometry/camera.h"

namespace lumitree {

// Surfels closer to the eye than this (planar depth, metres) are not drawn.
constexpr float kNearM = 1e-6f;

// floor and ceil of a value already clamped to a few pixels beyond the image, as an int. Without
// SSE4.1 (the x86-64 baseline) std::floor is a library call, and these run several times a leaf.
inline int FloorToInt(float x) {
  const int t = static_cast<int>(x);  // rounds towards zero
  return t - (static_cast<float>(t) > x);
}
inline int CeilToInt(float x) {
  const int t = static_cast<int>(x);
  return t + (static_cast<float>(t) < x);
}

// The camera in single precision: positions are float32 already, and float keeps
// sub-millimetre accuracy at the depths of a capture.
struct CameraFrame {
  Eigen::Matrix3f rotation;  // camera from world
  Eigen::Vector3f translation;
  float fx, fy, cx, cy;
  int w, h;
  // Taken once per view: every leaf's edge functions need them, and a division costs several
  // multiplications.
  float inv_fx, inv_fy;
  Eigen::Vector3f ray00;  // Ray(0, 0)

  explicit CameraFrame(const PinholeCamera& cam) {
    const Eigen::Isometry3d cam_from_world = cam.world_from_cam.inverse();
    rotation = cam_from_world.linear().cast<float>();
    translation = cam_from_world.translation().cast<float>();
    fx = static_cast<float>(cam.fl_x_px);
    fy = static_cast<float>(cam.fl_y_px);
    cx = static_cast<float>(cam.cx_px);
    cy = static_cast<float>(cam.cy_px);
    w = cam.width_px;
    h = cam.height_px;
    inv_fx = 1.0f / fx;
    inv_fy = 1.0f / fy;
    ray00 = Ray(0, 0);
  }
  // The ray through the centre of pixel (i, j) in camera axes, scaled to planar depth 1.
  Eigen::Vector3f Ray(int i, int j) const {
    return {(i + 0.5f - cx) / fx, -(j + 0.5f - cy) / fy, -1.0f};
  }
};

// The ray through pixel (i, j) (camera axes, planar depth 1) is affine in i and j, and so is its
// dot product with any fixed vector: a(i, j) = a00 + i di + j dj.
struct PixelAffine {
  float a00, di, dj;
  PixelAffine(const Eigen::Vector3f& vec, const CameraFrame& cf)
      : a00(vec.dot(cf.ray00)), di(vec.x() * cf.inv_fx), dj(-vec.y() * cf.inv_fy) {}
  PixelAffine(float a, float i, float j) : a00(a), di(i), dj(j) {}
  float At(int i, int j) const {
    return a00 + static_cast<float>(i) * di + static_cast<float>(j) * dj;
  }
  PixelAffine operator*(float k) const { return {k * a00, k * di, k * dj}; }
  PixelAffine operator-(const PixelAffine& o) const { return {a00 - o.a00, di - o.di, dj - o.dj}; }
};

// Slack for the sphere tests below: they must never reject what the exact ray-rectangle test
// would draw, whatever the rounding, so the radius grows by a part in 10^4 and the bounds by a
// twentieth of a pixel.
constexpr float kSphereRadiusSlack = 1e-4f;
constexpr float kSphereBoundSlackPx = 0.05f;

// Pixels whose centres a sphere's projection may cover, inclusive.
struct PixelBox {
  int col0, col1, row0, row1;
};

// The pixel box of the sphere (centre in camera axes, radius in metres) when the whole sphere lies
// beyond the near plane, and whether it does; an empty box (col1 = -1) when it does not. Written
// without branches, for SphereBoxes' loop over a block's lanes. Non-finite coordinates (far
// finite positions can overflow in the transform) clamp to the image's border or give an empty
// box, never an undefined conversion.
inline bool SphereBox(float x, float y, float z, float radius_m, const CameraFrame& cf,
                      PixelBox* box) {
  const float r = radius_m * (1.0f + kSphereRadiusSlack) + kNearM;
  const float depth = -z;
  const bool front = depth - r > kNearM;
  // Behind the near plane the bounds are meaningless but finite; the box is emptied below.
  const float inv_near = 1.0f / std::max(depth - r, kNearM);
  const float inv_far = 1.0f / std::max(depth + r, kNearM);
  // The extremes of coordinate / depth over the sphere's bounding box.
  const float xa = x - r, xb = x + r, ya = y - r, yb = y + r;
  const float ua = cf.cx + cf.fx * (xa * (xa >= 0.0f ? inv_far : inv_near));
  const float ub = cf.cx + cf.fx * (xb * (xb >= 0.0f ? inv_near : inv_far));
  const float va = cf.cy - cf.fy * (ya * (ya >= 0.0f ? inv_far : inv_near));
  const float vb = cf.cy - cf.fy * (yb * (yb >= 0.0f ? inv_near : inv_far));
  // Pixel centres i + 0.5 within the bounds, clamped to just outside the image before rounding,
  // so the conversion to int cannot overflow; NaN clamps to the lower end.
  const float u0 = std::min(ua, ub) - kSphereBoundSlackPx - 0.5f;
  const float u1 = std::max(ua, ub) + kSphereBoundSlackPx - 0.5f;
  const float v0 = std::min(va, vb) - kSphereBoundSlackPx - 0.5f;
  const float v1 = std::max(va, vb) + kSphereBoundSlackPx - 0.5f;
  const float wmax = static_cast<float>(cf.w) + 2.0f, hmax = static_cast<float>(cf.h) + 2.0f;
  const auto clamp = [](float v, float hi) { return std::min(hi, std::max(-2.0f, v)); };
  box->col0 = std::max(0, CeilToInt(clamp(u0, wmax)));
  box->col1 = std::min(front ? cf.w - 1 : -1, FloorToInt(clamp(u1, wmax)));
  box->row0 = std::max(0, CeilToInt(clamp(v0, hmax)));
  box->row1 = std::min(cf.h - 1, FloorToInt(clamp(v1, hmax)));
  return front;
}

inline bool Empty(const PixelBox& b) { return !(b.col0 <= b.col1 && b.row0 <= b.row1); }

}  // namespace lumitree
