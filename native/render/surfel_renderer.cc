#include "render/surfel_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "render/surfel_lanes.h"
#include "render/view_geometry.h"
#include "util/check.h"
#include "util/parallel.h"

namespace lumitree {
namespace {

constexpr uint32_t kNoLeaf = RenderedView::kNoLeaf;
constexpr float kInf = std::numeric_limits<float>::infinity();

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

// Whether anything in a block's sphere (world frame: centre, radius) may be drawn on a pixel
// centre: not when it lies wholly behind the eye, nor when it lies beyond the near plane with no
// pixel centre in its box. A block that reaches the near plane is cast leaf by leaf.
bool BlockMayShow(const Eigen::Vector4f& sphere_m, const CameraFrame& cf) {
  const Eigen::Vector3f c = cf.rotation * sphere_m.head<3>() + cf.translation;
  const float r = sphere_m.w() * (1.0f + kSphereRadiusSlack) + kNearM;
  if (!(-c.z() + r > kNearM)) return false;  // wholly behind the eye; also rejects NaN
  PixelBox box;
  return !SphereBox(c.x(), c.y(), c.z(), sphere_m.w(), cf, &box) || !Empty(box);
}

// Relative slack of the edge tests, which only prefilter: a pixel they pass still takes the exact
// ray-rectangle test, so they must never reject what that test accepts. A tenth of a per cent of
// the leaf's extent is far beyond float rounding.
constexpr float kEdgeSlack = 1e-3f;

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
      const float at_col_zero = edge_[k].a00 + static_cast<float>(j) * edge_[k].dj;
      const float root = at_col_zero * neg_inv_di_[k];
      if (edge_[k].di > 0.0f) {
        lo = std::max(lo, root);
      } else if (edge_[k].di < 0.0f) {
        hi = std::min(hi, root);
      } else if (!(at_col_zero >= 0.0f)) {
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

// Calls fn(pixel, depth, uv) for every pixel centre whose ray hits the surfel's rectangle (lane k
// of the block, leaf l). A lane whose box fits the 3 x 3 window was tested by ProjectBlock, and
// its hits are only handed on. For a larger box: the ray through a pixel meets the plane at
// planar depth t = (n . c) / (n . ray) and tangent offset u = t (u . ray) - u . c; each of the
// rectangle's four bounds, u >= u_min and so on, becomes the sign of an affine function of the
// pixel once multiplied by n . ray, whose sign is that of n . c for every hit in front of the eye.
// So the pixels of the box are first tested on those four edge functions (rasterisation without a
// division) and only the pixels inside take the exact test, the window's own operations.
template <typename Fn>
void CastLeaf(const SurfelColumns& columns, const CameraFrame& cf, const BlockInCamera& b, size_t k,
              size_t l, Fn&& fn) {
  if (b.window_fits[k]) {
    for (int hits = b.window_hits[k]; hits != 0; hits &= hits - 1) {
      const int w = __builtin_ctz(hits);
      const int i = b.col0[k] + w % BlockInCamera::kWindow,
                j = b.row0[k] + w / BlockInCamera::kWindow;
      fn(static_cast<size_t>(j) * cf.w + i, b.window_t[w][k],
         Eigen::Vector2f(b.window_u[w][k], b.window_v[w][k]));
    }
    return;
  }
  const PixelBox box{b.col0[k], b.col1[k], b.row0[k], b.row1[k]};
  if (Empty(box)) return;
  using C = SurfelColumns;
  const Eigen::Vector4f e(*columns(C::kU0, l), *columns(C::kU1, l), *columns(C::kV0, l),
                          *columns(C::kV1, l));
  const float nc = b.nc[k], uc = b.uc[k], vc = b.vc[k];
  const auto affine = [&](const float(*a)[BlockInCamera::kLanes]) {
    return PixelAffine(a[0][k], a[1][k], a[2][k]);
  };
  const PixelAffine an = affine(b.ray_dot[0]), au = affine(b.ray_dot[1]), av = affine(b.ray_dot[2]);
  if (!(std::abs(nc) > 0.0f)) return;  // the plane passes through the eye: seen edge-on
  const float sign = nc > 0.0f ? 1.0f : -1.0f;
  // sign * (nc * a_u - (uc + bound) * a_n) >= 0 and the like, each loosened by the slack times
  // the rectangle's size along that axis.
  const float slack_u = kEdgeSlack * (e(1) - e(0)), slack_v = kEdgeSlack * (e(3) - e(2));
  const EdgeSpans spans(std::array<PixelAffine, 4>{(au * nc - an * (uc + e(0) - slack_u)) * sign,
                                                   (an * (uc + e(1) + slack_u) - au * nc) * sign,
                                                   (av * nc - an * (vc + e(2) - slack_v)) * sign,
                                                   (an * (vc + e(3) + slack_v) - av * nc) * sign});
  for (int j = box.row0; j <= box.row1; ++j) {
    int i0, i1;
    if (!spans.Row(j, box, &i0, &i1)) continue;
    for (int i = i0; i <= i1; ++i) {
      const float along = an.At(i, j);
      if (!(std::abs(along) > 1e-7f)) continue;  // the ray runs along the plane
      const float t = nc / along;                // planar depth, since ray.z = -1
      if (!(t > kNearM) || !(t < kInf)) continue;
      const Eigen::Vector2f uv(t * au.At(i, j) - uc, t * av.At(i, j) - vc);
      if (Covers(e, uv)) fn(static_cast<size_t>(j) * cf.w + i, t, uv);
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

// What one worker's leaves produce: every hit, by band of pixels (PixelBands), and the nearest
// hit depth per pixel.
struct alignas(64) WorkerHits {
  std::vector<std::vector<Fragment>> band_fragments;
  std::vector<float> nearest_m;
};

}  // namespace

static_assert(SurfelRenderer::kLeavesPerBlock == BlockInCamera::kLanes,
              "a block of leaves is cast as one BlockInCamera");

struct SurfelRenderer::Scratch {
  SurfelColumns columns;
  std::vector<WorkerHits> workers;
  std::vector<uint32_t> covered;                     // pixels with a hit, in order
  std::vector<std::vector<Fragment>> pinhole_fills;  // per worker
};

namespace {

// Pixels p of band p >> shift: about kBands bands of consecutive pixels (whole powers of two),
// so that the merge can take the bands in parallel, each with only its own fragments.
struct PixelBands {
  static constexpr size_t kBands = 64;
  int shift = 0;
  size_t count = 1;
  explicit PixelBands(size_t pixels) {
    while ((pixels >> shift) > kBands) ++shift;
    count = (pixels + (size_t{1} << shift) - 1) >> shift;
  }
  size_t Of(size_t pixel) const { return pixel >> shift; }
  size_t Begin(size_t band) const { return band << shift; }
};

// The second step of CastAll, one band of pixels at a time.
HitBuffer MergeHits(const std::vector<WorkerHits>& workers, const PixelBands& bands, size_t n,
                    float same_surface_m, int threads) {
  // In this step HitBuffer::depth holds the squared distance to the leaf's mean point.
  HitBuffer hits(n);
  std::vector<float> nearest(n);
  ParallelChunks(bands.count, 1, threads, [&](size_t band0, size_t band1, int) {
    for (size_t band = band0; band < band1; ++band) {
      for (size_t p = bands.Begin(band); p < std::min(n, bands.Begin(band + 1)); ++p) {
        float d = kInf;
        for (const WorkerHits& w : workers) d = std::min(d, w.nearest_m[p]);
        nearest[p] = d;
      }
      for (const WorkerHits& w : workers) {
        for (const Fragment& f : w.band_fragments[band]) {
          if (f.depth_m <= nearest[f.pixel] + same_surface_m) {
            hits.Offer(f.pixel, f.uv_m.squaredNorm(), f.leaf, f.uv_m);
          }
        }
      }
    }
  });
  hits.depth = std::move(nearest);
  return hits;
}

// Two steps. The first casts every leaf once, keeping each hit and the nearest depth per pixel.
// The second chooses, among the hits within a voxel behind that depth (the same surface:
// neighbouring surfels overlap by their margins), the one nearest to its leaf's mean point, so
// each point of the surface takes the leaf that saw it; ties go to the lower leaf index. Both
// are order-free, so the result does not depend on the thread count, nor on which worker took
// which blocks (they are handed out kBlocksPerChunk at a time to whichever is free).
HitBuffer CastAll(const Model& model, const CameraFrame& cf, const RenderOptions& opt,
                  const SurfelColumns& columns, const std::vector<Eigen::Vector4f>& block_sphere_m,
                  std::vector<WorkerHits>* scratch) {
  constexpr size_t kBlocksPerChunk = 16;
  const size_t n = static_cast<size_t>(cf.w) * cf.h, leaves = model.leaf_count();
  const size_t blocks = block_sphere_m.size(), per_block = SurfelRenderer::kLeavesPerBlock;
  const float same_surface_m = static_cast<float>(model.voxel_m);
  const PixelBands bands(n);
  std::vector<WorkerHits>& workers = *scratch;
  workers.resize(WorkerCount((blocks + kBlocksPerChunk - 1) / kBlocksPerChunk, opt.threads));
  for (WorkerHits& w : workers) {
    w.nearest_m.assign(n, kInf);
    w.band_fragments.resize(bands.count);
    for (std::vector<Fragment>& f : w.band_fragments) f.clear();
  }
  ParallelChunks(blocks, kBlocksPerChunk, opt.threads, [&](size_t b0, size_t b1, int worker) {
    WorkerHits& w = workers[worker];
    BlockInCamera in_camera;
    for (size_t b = b0; b < b1; ++b) {
      if (!BlockMayShow(block_sphere_m[b], cf)) continue;
      const size_t l0 = b * per_block, count = std::min(leaves, l0 + per_block) - l0;
      ProjectBlock(columns, cf, l0, count, &in_camera);
      for (size_t lane = 0; lane < count; ++lane) {
        const size_t l = l0 + lane;
        CastLeaf(columns, cf, in_camera, lane, l,
                 [&](size_t p, float depth, const Eigen::Vector2f& uv) {
                   // More than a voxel behind this worker's nearest hit so far is more than a
                   // voxel behind the final nearest, which is no farther: MergeHits would drop
                   // it, so it is not kept.
                   if (depth > w.nearest_m[p] + same_surface_m) return;
                   w.nearest_m[p] = std::min(w.nearest_m[p], depth);
                   w.band_fragments[bands.Of(p)].push_back(
                       {static_cast<uint32_t>(p), static_cast<uint32_t>(l), depth, uv});
                 });
      }
    }
  });
  return MergeHits(workers, bands, n, same_surface_m, opt.threads);
}

// Per run of SurfelRenderer::kLeavesPerBlock leaves, a sphere holding every leaf's sphere: centred
// on the box of their positions (finite: the model reader refuses others).
std::vector<Eigen::Vector4f> BlockSpheres(const Model& model, const SurfelColumns& columns) {
  const std::vector<float>& radius_m = columns.column[SurfelColumns::kRadius];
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
// The fill of pixel (i, j) if it is a pinhole.
std::optional<Fragment> PinholeFill(const Model& model, const CameraFrame& cf, const HitBuffer& z,
                                    float behind_m, int i, int j) {
  const size_t p = static_cast<size_t>(j) * cf.w + i;
  int front = 0, not_front = 0;
  float best_d = kInf;
  uint32_t best_l = kNoLeaf;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      const int x = i + di, y = j + dj;
      if (!di && !dj) continue;
      const bool inside = x >= 0 && y >= 0 && x < cf.w && y < cf.h;
      const size_t q = inside ? static_cast<size_t>(y) * cf.w + x : p;
      if (!inside || z.leaf[q] == kNoLeaf || !(z.depth[q] + behind_m < z.depth[p])) {
        // Four of the eight not in front leave fewer than five that are: not a pinhole, and
        // most pixels of a surface end here.
        if (++not_front > 3) return std::nullopt;
        continue;
      }
      ++front;
      if (z.depth[q] < best_d || (z.depth[q] == best_d && z.leaf[q] < best_l)) {
        best_d = z.depth[q];
        best_l = z.leaf[q];
      }
    }
  }
  LUMITREE_DCHECK(front >= 5);
  const CameraSurfel s = ToCamera(model, cf, best_l, 1.0f);
  float depth = best_d;
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
  if (IntersectPlane(s, cf.Ray(i, j), &depth, &uv)) {
    uv = uv.cwiseMax(Eigen::Vector2f(s.extent_m(0), s.extent_m(2)))
             .cwiseMin(Eigen::Vector2f(s.extent_m(1), s.extent_m(3)));
  }
  return Fragment{static_cast<uint32_t>(p), best_l, depth, uv};
}

// Every pinhole is found on the unfilled buffer, then filled: each worker lists its fills, so
// the buffer is not copied.
void FillPinholes(const Model& model, const CameraFrame& cf, int threads, HitBuffer* z,
                  std::vector<std::vector<Fragment>>* fills) {
  constexpr size_t kRowsPerChunk = 4;
  const float behind_m = static_cast<float>(3.0 * model.voxel_m);
  const size_t rows = static_cast<size_t>(cf.h);
  fills->resize(WorkerCount((rows + kRowsPerChunk - 1) / kRowsPerChunk, threads));
  for (std::vector<Fragment>& f : *fills) f.clear();
  ParallelChunks(rows, kRowsPerChunk, threads, [&](size_t j0, size_t j1, int worker) {
    for (size_t j = j0; j < j1; ++j) {
      for (int i = 0; i < cf.w; ++i) {
        if (auto f = PinholeFill(model, cf, *z, behind_m, i, static_cast<int>(j))) {
          (*fills)[worker].push_back(*f);
        }
      }
    }
  });
  for (const std::vector<Fragment>& worker_fills : *fills) {
    for (const Fragment& f : worker_fills) {
      z->depth[f.pixel] = f.depth_m;
      z->leaf[f.pixel] = f.leaf;
      z->uv_m[f.pixel] = f.uv_m;
    }
  }
}

}  // namespace

Status RenderOptions::Check() const {
  if (!(splat_scale > 0.0 && splat_scale <= 16.0)) {
    return Status::Error("--splat-scale: expected a factor in (0, 16]");
  }
  return Status::Ok();
}

SurfelRenderer::SurfelRenderer(const Model& model, const RenderOptions& options)
    : model_(model), options_(options), scratch_(std::make_unique<Scratch>()) {
  scratch_->columns = ColumnsOf(model, static_cast<float>(options.splat_scale));
  block_sphere_m_ = BlockSpheres(model, scratch_->columns);
}

SurfelRenderer::~SurfelRenderer() = default;

RenderedView RenderView(const Model& model, const PinholeCamera& cam, const RenderOptions& opt) {
  return SurfelRenderer(model, opt).Render(cam);
}

// How far ahead of the pixel it shades the shading asks for a leaf's tables (Model::Prefetch),
// and, half as far ahead, for its colour term, whose index has arrived by then.
constexpr size_t kPrefetchPixels = 16;

RenderedView SurfelRenderer::Render(const PinholeCamera& cam) {
  const Model& model = model_;
  const RenderOptions& opt = options_;
  const CameraFrame cf(cam);
  const size_t n = static_cast<size_t>(cf.w) * cf.h;
  HitBuffer z = CastAll(model, cf, opt, scratch_->columns, block_sphere_m_, &scratch_->workers);
  if (opt.fill_pinholes) FillPinholes(model, cf, opt.threads, &z, &scratch_->pinhole_fills);

  RenderedView out;
  out.image.width = cf.w;
  out.image.height = cf.h;
  out.image.rgba.assign(4 * n, 0.0f);
  const Eigen::Matrix3d world_from_cam = cam.world_from_cam.linear();
  // Only covered pixels are shaded; listing them first shares the work evenly between threads
  // however the surface lies in the image.
  std::vector<uint32_t>& covered = scratch_->covered;
  covered.clear();
  for (size_t p = 0; p < n; ++p) {
    if (z.leaf[p] != kNoLeaf) covered.push_back(static_cast<uint32_t>(p));
  }
  ParallelChunks(covered.size(), 1024, opt.threads, [&](size_t c0, size_t c1, int) {
    for (size_t c = c0; c < c1; ++c) {
      if (c + kPrefetchPixels < c1) model.Prefetch(z.leaf[covered[c + kPrefetchPixels]]);
      if (c + kPrefetchPixels / 2 < c1)
        model.surfels.PrefetchColourTerm(z.leaf[covered[c + kPrefetchPixels / 2]]);
      const size_t p = covered[c];
      const uint32_t l = z.leaf[p];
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
    }
  });
  out.depth_m = std::move(z.depth);
  out.leaf = std::move(z.leaf);
  return out;
}

}  // namespace lumitree
