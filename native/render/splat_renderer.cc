#include "render/splat_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/parallel.h"

namespace lumitree {
namespace {

constexpr uint32_t kNoLeaf = std::numeric_limits<uint32_t>::max();
constexpr float kInf = std::numeric_limits<float>::infinity();

struct ZBuffer {
  std::vector<float> depth;
  std::vector<uint32_t> leaf;
  explicit ZBuffer(size_t n) : depth(n, kInf), leaf(n, kNoLeaf) {}
  // Nearer wins; at equal depth the lower leaf index wins, which makes merging order-free.
  void Offer(size_t p, float d, uint32_t l) {
    if (d < depth[p] || (d == depth[p] && l < leaf[p])) {
      depth[p] = d;
      leaf[p] = l;
    }
  }
};

}  // namespace

Status RenderOptions::Check() const {
  if (!(splat_scale > 0.0 && splat_scale <= 16.0)) {
    return Status::Error("--splat-scale: expected a factor in (0, 16]");
  }
  return Status::Ok();
}

RenderedView RenderView(const Model& model, const PinholeCamera& cam, const RenderOptions& opt) {
  const int w = cam.width_px, h = cam.height_px;
  const size_t n = static_cast<size_t>(w) * h;
  const size_t leaves = model.leaf_count();
  const double focal_px = std::sqrt(cam.fl_x_px * cam.fl_y_px);
  const Eigen::Isometry3d cam_from_world = cam.world_from_cam.inverse();
  // Single precision for the per-leaf projection: positions are float32 already, and float keeps
  // sub-millimetre accuracy at the depths of a capture.
  const Eigen::Matrix3f rotation_f = cam_from_world.linear().cast<float>();
  const Eigen::Vector3f translation_f = cam_from_world.translation().cast<float>();
  const float fx = static_cast<float>(cam.fl_x_px), fy = static_cast<float>(cam.fl_y_px);
  const float cx = static_cast<float>(cam.cx_px), cy = static_cast<float>(cam.cy_px);
  const float half_scale = static_cast<float>(0.5 * opt.splat_scale * model.voxel_m * focal_px);
  const Eigen::Vector3d eye = cam.CentreInWorld();

  // Splat: one z-buffer per worker over a contiguous range of leaves, then a pixel-wise merge.
  const int workers = WorkerCount(leaves, opt.threads);
  std::vector<ZBuffer> buffers(workers, ZBuffer(n));
  ParallelRanges(leaves, opt.threads, [&](size_t begin, size_t end, int worker) {
    ZBuffer& zb = buffers[worker];
    for (size_t l = begin; l < end; ++l) {
      const Eigen::Vector3f p = rotation_f * model.position_m[l] + translation_f;
      const float depth = -p.z();
      if (!(depth > 1e-6f)) continue;  // behind or at the eye
      const float inv = 1.0f / depth;
      const float u = cx + fx * p.x() * inv;
      const float v = cy - fy * p.y() * inv;
      const float half = half_scale * inv;
      // Entirely outside the image: skip before any rounding.
      if (u + half < 0.0f || v + half < 0.0f || u - half > w || v - half > h) continue;
      // Pixels whose centres (i + 0.5) fall inside [u - half, u + half]; at least the one
      // containing the projection.
      int i0 = static_cast<int>(std::ceil(u - half - 0.5f)), i1 = static_cast<int>(std::floor(u + half - 0.5f));
      int j0 = static_cast<int>(std::ceil(v - half - 0.5f)), j1 = static_cast<int>(std::floor(v + half - 0.5f));
      if (i1 < i0) i0 = i1 = static_cast<int>(std::floor(u));
      if (j1 < j0) j0 = j1 = static_cast<int>(std::floor(v));
      i0 = std::max(i0, 0);
      j0 = std::max(j0, 0);
      i1 = std::min(i1, w - 1);
      j1 = std::min(j1, h - 1);
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          zb.Offer(static_cast<size_t>(j) * w + i, depth, static_cast<uint32_t>(l));
        }
      }
    }
  });
  ZBuffer& z = buffers[0];
  for (int k = 1; k < workers; ++k) {
    for (size_t p = 0; p < n; ++p) z.Offer(p, buffers[k].depth[p], buffers[k].leaf[p]);
  }

  // Pinholes: an empty pixel mostly surrounded by surface, or a pixel showing a far surface
  // through a gap in a near one, takes the nearest surrounding leaf. 5 of 8 neighbours marks a
  // hole rather than a silhouette edge (where at most 5 neighbours lie on the near side, and
  // usually 3); "far" means 3 voxels behind the neighbour.
  if (opt.fill_pinholes) {
    const float behind_m = static_cast<float>(3.0 * model.voxel_m);
    std::vector<float> depth = z.depth;
    std::vector<uint32_t> leaf = z.leaf;
    ParallelFor(static_cast<size_t>(h), opt.threads, [&](size_t jj) {
      const int j = static_cast<int>(jj);
      for (int i = 0; i < w; ++i) {
        const size_t p = static_cast<size_t>(j) * w + i;
        int front = 0;
        float best_d = kInf;
        uint32_t best_l = kNoLeaf;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            if (!di && !dj) continue;
            const int x = i + di, y = j + dj;
            if (x < 0 || y < 0 || x >= w || y >= h) continue;
            const size_t q = static_cast<size_t>(y) * w + x;
            if (z.leaf[q] == kNoLeaf || !(z.depth[q] + behind_m < z.depth[p])) continue;
            ++front;
            if (z.depth[q] < best_d || (z.depth[q] == best_d && z.leaf[q] < best_l)) {
              best_d = z.depth[q];
              best_l = z.leaf[q];
            }
          }
        }
        if (front >= 5) {
          depth[p] = best_d;
          leaf[p] = best_l;
        }
      }
    });
    z.depth.swap(depth);
    z.leaf.swap(leaf);
  }

  RenderedView out;
  out.image.width = w;
  out.image.height = h;
  out.image.rgba.assign(4 * n, 0.0f);
  out.depth_m = z.depth;
  ParallelFor(n, opt.threads, [&](size_t p) {
    const uint32_t l = z.leaf[p];
    if (l == kNoLeaf) return;
    const Eigen::Vector3d dir = (eye - model.position_m[l].cast<double>()).normalized();
    Eigen::Vector3f rgb = model.Radiance(l, dir);
    if (!rgb.allFinite()) rgb.setZero();  // a model bug must not reach the image as NaN
    out.image.rgba[4 * p] = rgb.x();
    out.image.rgba[4 * p + 1] = rgb.y();
    out.image.rgba[4 * p + 2] = rgb.z();
    out.image.rgba[4 * p + 3] = 1.0f;
  });
  return out;
}

}  // namespace lumitree
