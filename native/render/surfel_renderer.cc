#include "render/surfel_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "util/parallel.h"

namespace lumitree {
namespace {

constexpr uint32_t kNoLeaf = RenderedView::kNoLeaf;
constexpr float kInf = std::numeric_limits<float>::infinity();
// Surfels closer to the eye than this (planar depth, metres) are not drawn.
constexpr float kNearM = 1e-6f;

// floor and ceil of a value already clamped to a few pixels beyond the image, as an int. Without
// SSE4.1 (the x86-64 baseline) std::floor is a library call, and these run several times a leaf.
int FloorToInt(float x) {
  const int t = static_cast<int>(x);  // rounds towards zero
  return t - (static_cast<float>(t) > x);
}
int CeilToInt(float x) {
  const int t = static_cast<int>(x);
  return t + (static_cast<float>(t) < x);
}

// The chosen hit per pixel, and where on its surfel it lies.
struct HitBuffer {
  std::vector<float> depth;
  std::vector<uint32_t> leaf;
  std::vector<Eigen::Vector2f> uv_m;
  explicit HitBuffer(size_t n)
      : depth(n, kInf), leaf(n, kNoLeaf), uv_m(n, Eigen::Vector2f::Zero()) {}
  // The smaller key wins (depth, or distance from the leaf's centre); at equal keys the lower
  // leaf index, which makes merging order-free.
  void Offer(size_t p, float key, uint32_t l, const Eigen::Vector2f& uv) {
    if (key < depth[p] || (key == depth[p] && l < leaf[p])) {
      depth[p] = key;
      leaf[p] = l;
      uv_m[p] = uv;
    }
  }
};

// The camera in single precision: positions are float32 already, and float keeps
// sub-millimetre accuracy at the depths of a capture.
struct CameraFrame {
  Eigen::Matrix3f rotation;  // camera from world
  Eigen::Vector3f translation;
  float fx, fy, cx, cy;
  int w, h;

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
  }
  // The ray through the centre of pixel (i, j) in camera axes, scaled to planar depth 1.
  Eigen::Vector3f Ray(int i, int j) const {
    return {(i + 0.5f - cx) / fx, -(j + 0.5f - cy) / fy, -1.0f};
  }
};

// A surfel in camera axes, its covered rectangle scaled about its centre.
struct CameraSurfel {
  Eigen::Vector3f centre, normal, u, v;
  Eigen::Vector4f extent_m;
};

CameraSurfel ToCamera(const Model& model, const CameraFrame& cf, size_t l, float scale) {
  const TangentBasis& b = model.surfels.basis(l);
  return {cf.rotation * model.position_m[l] + cf.translation, cf.rotation * model.surfels.normal(l),
          cf.rotation * b.u, cf.rotation * b.v, scale * model.surfels.extent_m(l)};
}

// Where the ray (camera axes, planar depth 1) meets the surfel's plane: planar depth and tangent
// offset, or nothing when the ray runs along the plane or meets it behind the eye.
bool IntersectPlane(const CameraSurfel& s, const Eigen::Vector3f& ray, float* depth,
                    Eigen::Vector2f* uv) {
  const float along = s.normal.dot(ray);
  if (!(std::abs(along) > 1e-7f * ray.norm())) return false;
  const float t = s.normal.dot(s.centre) / along;  // planar depth, since ray.z = -1
  if (!(t > kNearM) || !std::isfinite(t)) return false;
  const Eigen::Vector3f d = t * ray - s.centre;
  *depth = t;
  *uv = Eigen::Vector2f(d.dot(s.u), d.dot(s.v));
  return true;
}

bool Covers(const Eigen::Vector4f& e, const Eigen::Vector2f& uv) {
  return uv.x() >= e(0) && uv.x() <= e(1) && uv.y() >= e(2) && uv.y() <= e(3);
}

// Slack for the sphere tests below: they must never reject what the exact test (ForEachHit's
// ray-rectangle test) would draw, whatever the rounding, so the radius grows by a part in 10^4 and
// the bounds by a twentieth of a pixel.
constexpr float kSphereRadiusSlack = 1e-4f;
constexpr float kSphereBoundSlackPx = 0.05f;

// Pixels whose centres a sphere's projection may cover, inclusive.
struct PixelBox {
  int col0, col1, row0, row1;
};

enum class SphereView { kOff, kOn, kReachesNearPlane };

// Whether anything inside the sphere (centre in camera axes, radius in metres) may be drawn on a
// pixel centre: kOff when it lies wholly behind the eye, or when its projection's bounds hold no
// pixel centre; kOn with those bounds; kReachesNearPlane when part of it lies nearer than
// kNearM, where its projection has no bounds.
SphereView SpherePixels(const Eigen::Vector3f& centre, float radius_m, const CameraFrame& cf,
                        PixelBox* box) {
  const float r = radius_m * (1.0f + kSphereRadiusSlack) + kNearM;
  const float depth = -centre.z();
  if (!(depth + r > kNearM)) return SphereView::kOff;  // also rejects NaN
  if (!(depth - r > kNearM)) return SphereView::kReachesNearPlane;
  const float inv_near = 1.0f / (depth - r), inv_far = 1.0f / (depth + r);
  // The extremes of coordinate / depth over the sphere's bounding box.
  const auto lo = [&](float a) { return a * (a >= 0.0f ? inv_far : inv_near); };
  const auto hi = [&](float a) { return a * (a >= 0.0f ? inv_near : inv_far); };
  const float ua = cf.cx + cf.fx * lo(centre.x() - r), ub = cf.cx + cf.fx * hi(centre.x() + r);
  const float va = cf.cy - cf.fy * lo(centre.y() - r), vb = cf.cy - cf.fy * hi(centre.y() + r);
  const float u0 = std::min(ua, ub) - kSphereBoundSlackPx,
              u1 = std::max(ua, ub) + kSphereBoundSlackPx;
  const float v0 = std::min(va, vb) - kSphereBoundSlackPx,
              v1 = std::max(va, vb) + kSphereBoundSlackPx;
  // Pixel centres i + 0.5 in [u0, u1]. Clamped to just outside the image before rounding, so the
  // conversion to int cannot overflow.
  const auto clamp = [](float x, int n) { return std::clamp(x, -2.0f, n + 2.0f); };
  box->col0 = std::max(0, CeilToInt(clamp(u0 - 0.5f, cf.w)));
  box->col1 = std::min(cf.w - 1, FloorToInt(clamp(u1 - 0.5f, cf.w)));
  box->row0 = std::max(0, CeilToInt(clamp(v0 - 0.5f, cf.h)));
  box->row1 = std::min(cf.h - 1, FloorToInt(clamp(v1 - 0.5f, cf.h)));
  if (!(box->col0 <= box->col1 && box->row0 <= box->row1)) return SphereView::kOff;
  return SphereView::kOn;
}

// The ray through pixel (i, j) (camera axes, planar depth 1) is affine in i and j, and so is its
// dot product with any fixed vector: a(i, j) = a00 + i di + j dj.
struct PixelAffine {
  float a00, di, dj;
  PixelAffine(const Eigen::Vector3f& vec, const CameraFrame& cf)
      : a00(vec.dot(cf.Ray(0, 0))), di(vec.x() / cf.fx), dj(-vec.y() / cf.fy) {}
  PixelAffine(float a, float i, float j) : a00(a), di(i), dj(j) {}
  float At(int i, int j) const {
    return a00 + static_cast<float>(i) * di + static_cast<float>(j) * dj;
  }
  PixelAffine operator*(float k) const { return {k * a00, k * di, k * dj}; }
  PixelAffine operator-(const PixelAffine& o) const { return {a00 - o.a00, di - o.di, dj - o.dj}; }
};

// The columns of row j where every edge function is at least zero: each edge with a slope
// along the row bounds the column from one side, at its root; one without either holds the
// whole row or none of it. The reciprocal slopes are taken once per leaf.
class EdgeSpans {
 public:
  explicit EdgeSpans(const std::array<PixelAffine, 4>& edge) : edge_(edge) {
    for (size_t k = 0; k < 4; ++k) neg_inv_di_[k] = edge[k].di != 0.0f ? -1.0f / edge[k].di : 0.0f;
  }
  bool Row(int j, const PixelBox& box, int* i0, int* i1) const {
    float lo = static_cast<float>(box.col0), hi = static_cast<float>(box.col1);
    for (size_t k = 0; k < 4; ++k) {
      const float at_col0 = edge_[k].a00 + static_cast<float>(j) * edge_[k].dj;
      const float root = at_col0 * neg_inv_di_[k];
      if (edge_[k].di > 0.0f) {
        lo = std::max(lo, root);
      } else if (edge_[k].di < 0.0f) {
        hi = std::min(hi, root);
      } else if (!(at_col0 >= 0.0f)) {
        return false;
      }
    }
    if (!(lo <= hi)) return false;
    *i0 = CeilToInt(lo);
    *i1 = FloorToInt(hi);
    return *i0 <= *i1;
  }

 private:
  std::array<PixelAffine, 4> edge_;
  std::array<float, 4> neg_inv_di_;
};

// Relative slack of the edge tests, which only prefilter: a pixel they pass still takes the exact
// ray-rectangle test, so they must never reject what that test accepts. A tenth of a per cent of
// the leaf's extent is far beyond float rounding.
constexpr float kEdgeSlack = 1e-3f;

// Calls fn(pixel, depth, uv) for every pixel centre whose ray hits the surfel's rectangle. The ray
// through a pixel meets the plane at planar depth t = (n . c) / (n . ray) and tangent offset
// u = t (u . ray) - u . c; each of the rectangle's four bounds, u >= u_min and so on, becomes the
// sign of an affine function of the pixel once multiplied by n . ray, whose sign is that of n . c
// for every hit in front of the eye. So the pixels of the sphere's box are first tested on those
// four edge functions (rasterisation without a division) and only the pixels inside take the
// exact test. A leaf whose sphere reaches the near plane (within a voxel or so of the eye) is not
// drawn. `radius_m` bounds the scaled rectangle about the leaf's position.
template <typename Fn>
void ForEachHit(const Model& model, const CameraFrame& cf, size_t l, float scale, float radius_m,
                Fn&& fn) {
  PixelBox box;
  if (SpherePixels(cf.rotation * model.position_m[l] + cf.translation, radius_m, cf, &box) !=
      SphereView::kOn) {
    return;
  }
  const CameraSurfel s = ToCamera(model, cf, l, scale);
  const float nc = s.normal.dot(s.centre), uc = s.u.dot(s.centre), vc = s.v.dot(s.centre);
  if (!(std::abs(nc) > 0.0f)) return;  // the plane passes through the eye: seen edge-on
  const float sign = nc > 0.0f ? 1.0f : -1.0f;
  const PixelAffine an(s.normal, cf), au(s.u, cf), av(s.v, cf);
  // sign * (nc * a_u - (uc + bound) * a_n) >= 0 and the like, each loosened by the slack times
  // the rectangle's size along that axis.
  const Eigen::Vector4f& e = s.extent_m;
  const float slack_u = kEdgeSlack * (e(1) - e(0)), slack_v = kEdgeSlack * (e(3) - e(2));
  const std::array<PixelAffine, 4> edge = {
      (au * nc - an * (uc + e(0) - slack_u)) * sign, (an * (uc + e(1) + slack_u) - au * nc) * sign,
      (av * nc - an * (vc + e(2) - slack_v)) * sign, (an * (vc + e(3) + slack_v) - av * nc) * sign};
  const EdgeSpans spans(edge);
  for (int j = box.row0; j <= box.row1; ++j) {
    int i0, i1;
    if (!spans.Row(j, box, &i0, &i1)) continue;
    for (int i = i0; i <= i1; ++i) {
      const float along = an.At(i, j);
      if (!(std::abs(along) > 1e-7f)) continue;  // the ray runs along the plane
      const float t = nc / along;                // planar depth, since ray.z = -1
      if (!(t > kNearM) || !(t < kInf)) continue;
      const Eigen::Vector2f uv(t * au.At(i, j) - uc, t * av.At(i, j) - vc);
      if (Covers(s.extent_m, uv)) fn(static_cast<size_t>(j) * cf.w + i, t, uv);
    }
  }
}

// One ray-surfel hit.
struct Fragment {
  uint32_t pixel;
  uint32_t leaf;
  float depth_m;
  Eigen::Vector2f uv_m;
};

// What one worker's leaves produce: every hit, and the nearest hit depth per pixel.
struct alignas(64) WorkerHits {
  std::vector<Fragment> fragments;
  std::vector<float> nearest_m;
};

}  // namespace

struct SurfelRenderer::Scratch {
  std::vector<WorkerHits> workers;
};

namespace {

// Two steps. The first casts every leaf once, keeping each hit and the nearest depth per pixel.
// The second chooses, among the hits within a voxel behind that depth (the same surface:
// neighbouring surfels overlap by their margins), the one nearest to its leaf's mean point, so
// each point of the surface takes the leaf that saw it; ties go to the lower leaf index. Both
// are order-free, so the result does not depend on the thread count. Worker k takes blocks k,
// k + workers, ..., which spreads the on-screen blocks evenly.
HitBuffer CastAll(const Model& model, const CameraFrame& cf, const RenderOptions& opt,
                  const std::vector<float>& leaf_radius_m,
                  const std::vector<Eigen::Vector4f>& block_sphere_m,
                  std::vector<WorkerHits>* scratch) {
  const size_t n = static_cast<size_t>(cf.w) * cf.h, leaves = model.leaf_count();
  const size_t blocks = block_sphere_m.size(), per_block = SurfelRenderer::kLeavesPerBlock;
  const float scale = static_cast<float>(opt.splat_scale);
  const float same_surface_m = static_cast<float>(model.voxel_m);
  std::vector<WorkerHits>& workers = *scratch;
  workers.resize(WorkerCount(blocks, opt.threads));
  const size_t stride = workers.size();
  ParallelRanges(stride, opt.threads, [&](size_t begin, size_t end, int) {
    for (size_t k = begin; k < end; ++k) {
      WorkerHits& w = workers[k];
      w.nearest_m.assign(n, kInf);
      w.fragments.clear();
      for (size_t b = k; b < blocks; b += stride) {
        const Eigen::Vector4f& sphere = block_sphere_m[b];
        PixelBox box;
        if (SpherePixels(cf.rotation * sphere.head<3>() + cf.translation, sphere.w(), cf, &box) ==
            SphereView::kOff) {
          continue;
        }
        for (size_t l = b * per_block; l < std::min(leaves, (b + 1) * per_block); ++l) {
          ForEachHit(model, cf, l, scale, leaf_radius_m[l],
                     [&](size_t p, float depth, const Eigen::Vector2f& uv) {
                       w.nearest_m[p] = std::min(w.nearest_m[p], depth);
                       w.fragments.push_back(
                           {static_cast<uint32_t>(p), static_cast<uint32_t>(l), depth, uv});
                     });
        }
      }
    }
  });
  std::vector<float> nearest = workers[0].nearest_m;
  for (size_t k = 1; k < workers.size(); ++k) {
    for (size_t p = 0; p < n; ++p) nearest[p] = std::min(nearest[p], workers[k].nearest_m[p]);
  }
  // In this step HitBuffer::depth holds the squared distance to the leaf's mean point.
  HitBuffer hits(n);
  for (const WorkerHits& w : workers) {
    for (const Fragment& f : w.fragments) {
      if (f.depth_m <= nearest[f.pixel] + same_surface_m) {
        hits.Offer(f.pixel, f.uv_m.squaredNorm(), f.leaf, f.uv_m);
      }
    }
  }
  hits.depth = std::move(nearest);
  return hits;
}

// The sphere about each leaf's position that covers its rectangle scaled by `scale`.
std::vector<float> LeafRadii(const Model& model, float scale) {
  std::vector<float> radius_m(model.leaf_count());
  for (size_t l = 0; l < radius_m.size(); ++l) radius_m[l] = scale * model.surfels.DiscRadius(l);
  return radius_m;
}

// Per run of SurfelRenderer::kLeavesPerBlock leaves, a sphere holding every leaf's sphere: centred
// on the box of their positions (finite: the model reader refuses others).
std::vector<Eigen::Vector4f> BlockSpheres(const Model& model, const std::vector<float>& radius_m) {
  const size_t per_block = SurfelRenderer::kLeavesPerBlock;
  const size_t leaves = model.leaf_count(), blocks = (leaves + per_block - 1) / per_block;
  std::vector<Eigen::Vector4f> sphere_m(blocks);
  for (size_t b = 0; b < blocks; ++b) {
    const size_t l0 = b * per_block, l1 = std::min(leaves, l0 + per_block);
    Eigen::Vector3f lo = model.position_m[l0], hi = lo;
    for (size_t l = l0; l < l1; ++l) {
      lo = lo.cwiseMin(model.position_m[l]);
      hi = hi.cwiseMax(model.position_m[l]);
    }
    const Eigen::Vector3f centre = 0.5f * (lo + hi);
    float radius = 0.0f;
    for (size_t l = l0; l < l1; ++l) {
      radius = std::max(radius, (model.position_m[l] - centre).norm() + radius_m[l]);
    }
    sphere_m[b] =
        Eigen::Vector4f(centre.x(), centre.y(), centre.z(), radius * (1.0f + kSphereRadiusSlack));
  }
  return sphere_m;
}

// Pinholes: an empty pixel mostly surrounded by surface, or a pixel showing a far surface through
// a gap in a near one, takes the nearest surrounding leaf, hit where its plane meets this pixel's
// ray (clamped to its rectangle). 5 of 8 neighbours marks a hole rather than a silhouette edge
// (where at most 5 neighbours lie on the near side, and usually 3); "far" means 3 voxels behind
// the neighbour.
void FillPinholes(const Model& model, const CameraFrame& cf, int threads, HitBuffer* z) {
  const float behind_m = static_cast<float>(3.0 * model.voxel_m);
  HitBuffer out = *z;
  ParallelFor(static_cast<size_t>(cf.h), threads, [&](size_t jj) {
    const int j = static_cast<int>(jj);
    for (int i = 0; i < cf.w; ++i) {
      const size_t p = static_cast<size_t>(j) * cf.w + i;
      int front = 0;
      float best_d = kInf;
      uint32_t best_l = kNoLeaf;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int x = i + di, y = j + dj;
          if ((!di && !dj) || x < 0 || y < 0 || x >= cf.w || y >= cf.h) continue;
          const size_t q = static_cast<size_t>(y) * cf.w + x;
          if (z->leaf[q] == kNoLeaf || !(z->depth[q] + behind_m < z->depth[p])) continue;
          ++front;
          if (z->depth[q] < best_d || (z->depth[q] == best_d && z->leaf[q] < best_l)) {
            best_d = z->depth[q];
            best_l = z->leaf[q];
          }
        }
      }
      if (front < 5) continue;
      const CameraSurfel s = ToCamera(model, cf, best_l, 1.0f);
      float depth = best_d;
      Eigen::Vector2f uv = Eigen::Vector2f::Zero();
      if (IntersectPlane(s, cf.Ray(i, j), &depth, &uv)) {
        uv = uv.cwiseMax(Eigen::Vector2f(s.extent_m(0), s.extent_m(2)))
                 .cwiseMin(Eigen::Vector2f(s.extent_m(1), s.extent_m(3)));
      }
      out.depth[p] = depth;
      out.leaf[p] = best_l;
      out.uv_m[p] = uv;
    }
  });
  *z = std::move(out);
}

}  // namespace

Status RenderOptions::Check() const {
  if (!(splat_scale > 0.0 && splat_scale <= 16.0)) {
    return Status::Error("--splat-scale: expected a factor in (0, 16]");
  }
  return Status::Ok();
}

SurfelRenderer::SurfelRenderer(const Model& model, const RenderOptions& options)
    : model_(model),
      options_(options),
      leaf_radius_m_(LeafRadii(model, static_cast<float>(options.splat_scale))),
      block_sphere_m_(BlockSpheres(model, leaf_radius_m_)),
      scratch_(std::make_unique<Scratch>()) {}

SurfelRenderer::~SurfelRenderer() = default;

RenderedView RenderView(const Model& model, const PinholeCamera& cam, const RenderOptions& opt) {
  return SurfelRenderer(model, opt).Render(cam);
}

RenderedView SurfelRenderer::Render(const PinholeCamera& cam) {
  const Model& model = model_;
  const RenderOptions& opt = options_;
  const CameraFrame cf(cam);
  const size_t n = static_cast<size_t>(cf.w) * cf.h;
  HitBuffer z = CastAll(model, cf, opt, leaf_radius_m_, block_sphere_m_, &scratch_->workers);
  if (opt.fill_pinholes) FillPinholes(model, cf, opt.threads, &z);

  RenderedView out;
  out.image.width = cf.w;
  out.image.height = cf.h;
  out.image.rgba.assign(4 * n, 0.0f);
  const Eigen::Matrix3d world_from_cam = cam.world_from_cam.linear();
  ParallelFor(n, opt.threads, [&](size_t p) {
    const uint32_t l = z.leaf[p];
    if (l == kNoLeaf) return;
    const int i = static_cast<int>(p % cf.w), j = static_cast<int>(p / cf.w);
    // This pixel's own direction towards the camera: the reverse of its ray.
    const Eigen::Vector3d dir = -(world_from_cam * cf.Ray(i, j).cast<double>()).normalized();
    Eigen::Vector3f rgb = model.Radiance(l, z.uv_m[p], dir);
    if (!rgb.allFinite()) rgb.setZero();  // a model bug must not reach the image as NaN
    rgb = rgb.cwiseMax(0.0f);             // a colour term may overshoot below black
    out.image.rgba[4 * p] = rgb.x();
    out.image.rgba[4 * p + 1] = rgb.y();
    out.image.rgba[4 * p + 2] = rgb.z();
    out.image.rgba[4 * p + 3] = 1.0f;
  });
  out.depth_m = std::move(z.depth);
  out.leaf = std::move(z.leaf);
  return out;
}

}  // namespace lumitree
