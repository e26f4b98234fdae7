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

// Slack for the sphere tests below: they must never reject what the exact test (Project,
// RowSpan) would draw, whatever the rounding, so the radius grows by a part in 10^4 and the bounds
// by a twentieth of a pixel.
constexpr float kSphereRadiusSlack = 1e-4f;
constexpr float kSphereBoundSlackPx = 0.05f;

// Whether anything inside the sphere (centre in camera axes, radius in metres) may be drawn on a
// pixel centre: false when it lies wholly behind the eye, or when its projection's bounds hold no
// pixel centre (with RowSpan's widening). A sphere reaching behind the near depth is kept, and the
// exact test decides.
bool SphereMayCoverPixel(const Eigen::Vector3f& centre, float radius_m, const CameraFrame& cf) {
  const float r = radius_m * (1.0f + kSphereRadiusSlack) + kNearM;
  const float depth = -centre.z();
  if (!(depth + r > kNearM)) return false;  // also rejects NaN
  if (!(depth - r > kNearM)) return true;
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
  const float col0 = std::max(0.0f, std::ceil(u0 - 0.51f));
  const float col1 = std::min(cf.w - 1.0f, std::floor(u1 - 0.49f));
  const float row0 = std::max(0.0f, std::ceil(v0 - 0.5f));
  const float row1 = std::min(cf.h - 1.0f, std::floor(v1 - 0.5f));
  return col0 <= col1 && row0 <= row1;
}

// The surfel's rectangle projected: a convex quadrilateral in pixel coordinates, its corners in
// order around it, and the rows whose centres it may cover.
struct Footprint {
  std::array<Eigen::Vector2f, 4> corner_px;
  int row0, row1;
};

// False when the surfel is off screen or reaches behind the eye.
bool Project(const CameraSurfel& s, const CameraFrame& cf, Footprint* fp) {
  float u0 = kInf, u1 = -kInf, v0 = kInf, v1 = -kInf;
  // (u_min, v_min), (u_max, v_min), (u_max, v_max), (u_min, v_max): around the rectangle.
  constexpr int kU[4] = {0, 1, 1, 0}, kV[4] = {2, 2, 3, 3};
  for (int c = 0; c < 4; ++c) {
    const Eigen::Vector3f p = s.centre + s.u * s.extent_m(kU[c]) + s.v * s.extent_m(kV[c]);
    const float depth = -p.z();
    if (!(depth > kNearM)) return false;
    fp->corner_px[c] =
        Eigen::Vector2f(cf.cx + cf.fx * p.x() / depth, cf.cy - cf.fy * p.y() / depth);
    u0 = std::min(u0, fp->corner_px[c].x());
    u1 = std::max(u1, fp->corner_px[c].x());
    v0 = std::min(v0, fp->corner_px[c].y());
    v1 = std::max(v1, fp->corner_px[c].y());
  }
  if (!(u1 >= 0.0f && v1 >= 0.0f && u0 <= cf.w && v0 <= cf.h)) return false;  // also rejects NaN
  // Rows whose centres j + 0.5 lie inside [v0, v1].
  fp->row0 = std::max(0, static_cast<int>(std::ceil(v0 - 0.5f)));
  fp->row1 = std::min(cf.h - 1, static_cast<int>(std::floor(v1 - 0.5f)));
  return true;
}

// The columns whose centres on row j may lie inside the quadrilateral: where the row's centre
// line crosses its edges, widened by a hundredth of a pixel (the ray-plane test decides).
bool RowSpan(const Footprint& fp, int j, int width, int* i0, int* i1) {
  const float y = j + 0.5f;
  float x0 = kInf, x1 = -kInf;
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector2f& a = fp.corner_px[e];
    const Eigen::Vector2f& b = fp.corner_px[(e + 1) % 4];
    if ((y < a.y() && y < b.y()) || (y > a.y() && y > b.y())) continue;
    const float dy = b.y() - a.y();
    const float x = std::abs(dy) > 1e-12f ? a.x() + (y - a.y()) / dy * (b.x() - a.x()) : a.x();
    x0 = std::min({x0, x, std::abs(dy) > 1e-12f ? x : b.x()});
    x1 = std::max({x1, x, std::abs(dy) > 1e-12f ? x : b.x()});
  }
  if (!(x0 <= x1)) return false;
  *i0 = std::max(0, static_cast<int>(std::ceil(x0 - 0.51f)));
  *i1 = std::min(width - 1, static_cast<int>(std::floor(x1 - 0.49f)));
  return *i0 <= *i1;
}

// Calls fn(pixel, depth, uv) for every pixel centre whose ray hits the surfel's rectangle. Along
// a row the ray (planar depth 1) moves by (1 / fx, 0, 0), so its dot products with the normal and
// the tangent axes are linear in the column: per pixel one division and two multiply-adds.
// `radius_m` bounds the scaled rectangle about the leaf's position: a cheap test on it skips the
// leaves that cannot cover a pixel centre.
template <typename Fn>
void ForEachHit(const Model& model, const CameraFrame& cf, size_t l, float scale, float radius_m,
                Fn&& fn) {
  if (!SphereMayCoverPixel(cf.rotation * model.position_m[l] + cf.translation, radius_m, cf)) {
    return;
  }
  const CameraSurfel s = ToCamera(model, cf, l, scale);
  Footprint fp;
  if (!Project(s, cf, &fp)) return;
  const float nc = s.normal.dot(s.centre), uc = s.u.dot(s.centre), vc = s.v.dot(s.centre);
  const Eigen::Vector3f step(s.normal.x() / cf.fx, s.u.x() / cf.fx, s.v.x() / cf.fx);
  for (int j = fp.row0; j <= fp.row1; ++j) {
    int i0, i1;
    if (!RowSpan(fp, j, cf.w, &i0, &i1)) continue;
    const Eigen::Vector3f ray = cf.Ray(i0, j);
    const Eigen::Vector3f start(s.normal.dot(ray), s.u.dot(ray), s.v.dot(ray));
    for (int i = i0; i <= i1; ++i) {
      const Eigen::Vector3f a = start + static_cast<float>(i - i0) * step;
      if (!(std::abs(a.x()) > 1e-7f)) continue;  // the ray runs along the plane
      const float t = nc / a.x();                // planar depth, since ray.z = -1
      if (!(t > kNearM) || !(t < kInf)) continue;
      const Eigen::Vector2f uv(t * a.y() - uc, t * a.z() - vc);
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
        if (!SphereMayCoverPixel(cf.rotation * sphere.head<3>() + cf.translation, sphere.w(), cf)) {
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
    sphere_m[b] << centre, radius * (1.0f + kSphereRadiusSlack);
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
