#include "fit/colour_term.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "lightfield/held_out_views.h"
#include "util/parallel.h"

namespace lumitree {
namespace {

constexpr int kSlopeParameters = 6;  // 3 channels x 2 tangent axes
// A point spread (standard deviation) below this fraction of the voxel along an axis fixes no
// slope along it, as for the surfel's own plane (lightfield/leaf_surface.h).
constexpr double kMinSpreadVoxels = 0.1;

// The median of `v`, reordering a copy kept in `scratch`.
double Median(const std::vector<double>& v, std::vector<double>* scratch) {
  scratch->assign(v.begin(), v.end());
  auto mid = scratch->begin() + scratch->size() / 2;
  std::nth_element(scratch->begin(), mid, scratch->end());
  return *mid;
}

struct LinearTerm {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 2> slope = Eigen::Matrix<double, 3, 2>::Zero();
  Eigen::Vector3d At(const Eigen::Vector2f& uv) const { return offset + slope * uv.cast<double>(); }
};

// Up to two tangent axes as columns, and the normal equations reduced to them: sizes set at run
// time, at most 2, so that Eigen keeps them on the stack (this runs for every leaf, several times)
// and inverts them as it does any dynamic-size matrix.
using SpreadAxesMatrix = Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::ColMajor, 2, 2>;
using ReducedMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 2, 2>;

// The tangent axes along which the samples spread (their weighted covariance about their own
// mean), so that samples bunched off the leaf's centre fix no slope: columns of unit vectors.
SpreadAxesMatrix SpreadAxes(const Eigen::Matrix2d& spread, double voxel_m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(spread);
  const double floor = (kMinSpreadVoxels * voxel_m) * (kMinSpreadVoxels * voxel_m);
  int count = 0;
  for (int k = 0; k < 2; ++k) count += eig.eigenvalues()(k) > floor;
  SpreadAxesMatrix axes(2, count);
  int col = 0;
  for (int k = 0; k < 2; ++k) {
    if (eig.eigenvalues()(k) > floor) axes.col(col++) = eig.eigenvectors().col(k);
  }
  return axes;
}

// Weighted least squares, min sum w |r - c - G uv|^2, with the slope G along the axes the
// samples spread along (zero along the others) and the offset c zero unless `with_offset`.
LinearTerm SolveLinear(std::span<const Eigen::Vector3f> r, std::span<const Eigen::Vector2f> uv,
                       const std::vector<double>& w, double voxel_m, bool with_offset) {
  double weight = 0.0;
  Eigen::Vector2d uv_sum = Eigen::Vector2d::Zero();
  Eigen::Vector3d r_sum = Eigen::Vector3d::Zero();
  for (size_t s = 0; s < r.size(); ++s) {
    weight += w[s];
    uv_sum += w[s] * uv[s].cast<double>();
    r_sum += w[s] * r[s].cast<double>();
  }
  LinearTerm t;
  if (!(weight > 0.0)) return t;
  const Eigen::Vector2d uv_mean = uv_sum / weight;
  const Eigen::Vector3d r_mean = r_sum / weight;
  // Normal equations about the means for the offset fit, about the leaf's position without.
  const Eigen::Vector2d uv_0 = with_offset ? uv_mean : Eigen::Vector2d::Zero();
  const Eigen::Vector3d r_0 = with_offset ? r_mean : Eigen::Vector3d::Zero();
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero(), spread = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 3, 2> b = Eigen::Matrix<double, 3, 2>::Zero();
  for (size_t s = 0; s < r.size(); ++s) {
    const Eigen::Vector2d x = uv[s].cast<double>() - uv_0, d = uv[s].cast<double>() - uv_mean;
    a += w[s] * x * x.transpose();
    spread += w[s] * d * d.transpose();
    b += w[s] * (r[s].cast<double>() - r_0) * x.transpose();
  }
  const auto axes = SpreadAxes(spread / weight, voxel_m);
  if (axes.cols() > 0) {
    const ReducedMatrix reduced = axes.transpose() * a * axes;
    const ReducedMatrix inverse = reduced.inverse();
    t.slope = (b * axes) * inverse * axes.transpose();
  }
  if (with_offset) t.offset = r_mean - t.slope * uv_mean;
  return t;
}

// Whether the samples call for the slope of `t`, by the Bayesian information criterion on the
// weighted squared residuals with and without it under the final weights `w`: 3n residual
// components, 6 more parameters. Without the slope the offset is the residuals' weighted mean,
// so an offset alone never buys a term.
bool SlopeCalledFor(std::span<const Eigen::Vector3f> r, std::span<const Eigen::Vector2f> uv,
                    const std::vector<double>& w, const LinearTerm& t, const ColourTermOptions& o,
                    bool with_offset) {
  const size_t n = r.size();
  Eigen::Vector3d flat = Eigen::Vector3d::Zero();
  if (with_offset) {
    double weight = 0.0;
    for (size_t s = 0; s < n; ++s) {
      flat += w[s] * r[s].cast<double>();
      weight += w[s];
    }
    if (weight > 0.0) flat /= weight;
  }
  double sse0 = 0.0, sse1 = 0.0;
  for (size_t s = 0; s < n; ++s) {
    sse0 += w[s] * (r[s].cast<double>() - flat).squaredNorm();
    sse1 += w[s] * (r[s].cast<double>() - t.At(uv[s])).squaredNorm();
  }
  const double components = 3.0 * static_cast<double>(n);
  const double floor = components * o.min_sigma * o.min_sigma;
  sse0 = std::max(sse0, floor);
  sse1 = std::max(sse1, floor);
  return components * std::log(sse0 / sse1) > kSlopeParameters * std::log(components);
}

}  // namespace

ColourTermFit FitColourTerm(std::span<const Eigen::Vector3f> r, std::span<const Eigen::Vector2f> uv,
                            double voxel_m, const ColourTermOptions& o, bool with_offset) {
  ColourTermFit fit;
  const size_t n = r.size();
  // Fewer samples than parameters per channel pair cannot select a term.
  if (n < 3) return fit;
  // Every leaf is fitted, each from a few dozen samples: the buffers are kept per thread.
  thread_local std::vector<double> w, e, median_scratch, previous_w;
  w.assign(n, 1.0);
  e.resize(n);
  LinearTerm t;
  auto update_weights = [&]() {
    for (size_t s = 0; s < n; ++s) e[s] = (r[s].cast<double>() - t.At(uv[s])).norm();
    // The median residual norm of a 3-D Gaussian is 1.538 sigma.
    const double sigma = std::max(Median(e, &median_scratch) / 1.538, o.min_sigma);
    for (size_t s = 0; s < n; ++s)
      w[s] = e[s] <= o.huber_k * sigma    ? 1.0
             : e[s] <= o.reject_k * sigma ? o.huber_k * sigma / e[s]
                                          : 0.0;
  };
  // From the unweighted fit: weighed against no term at all, the smaller side of an edge lies
  // beyond reject_k of the larger side's spread and would never be fitted.
  t = SolveLinear(r, uv, w, voxel_m, with_offset);
  previous_w = w;
  update_weights();
  for (int it = 0; it < o.reweightings; ++it) {
    // Weights that the last pass left as they were give the same solve and weights again: the
    // passes have reached their fixed point (where every residual lies within huber_k sigma,
    // at the first).
    if (w == previous_w) break;
    previous_w = w;
    t = SolveLinear(r, uv, w, voxel_m, with_offset);
    update_weights();
  }
  fit.selected = SlopeCalledFor(r, uv, w, t, o, with_offset);
  if (fit.selected) {
    fit.rgb_per_m = t.slope.cast<float>();
    fit.offset_rgb = t.offset.cast<float>();
  }
  return fit;
}

namespace {

// One leaf's residuals under the fitted model and where on the surfel they were seen: those of
// the held-out views (lightfield/held_out_views.h) apart.
struct LeafResiduals {
  std::vector<Eigen::Vector3f> fit_rgb, held_out_rgb;
  std::vector<Eigen::Vector2f> fit_uv_m, held_out_uv_m;

  void Gather(const LightField& lf, const Model& model, size_t leaf) {
    fit_rgb.clear();
    held_out_rgb.clear();
    fit_uv_m.clear();
    held_out_uv_m.clear();
    for (const LightFieldSample& s : lf.SamplesOf(leaf)) {
      const Eigen::Vector3f r =
          s.rgb() - model.AppearanceAt(leaf, s.uv_m(), s.dir_to_camera().cast<double>());
      const bool held_out = IsHeldOutView(s.view());
      (held_out ? held_out_rgb : fit_rgb).push_back(r);
      (held_out ? held_out_uv_m : fit_uv_m).push_back(s.uv_m());
    }
  }
};

// Whether the held-out views' samples agree with the term: their squared residuals are smaller
// with it (as the renderer applies it, clamped to the voxel) than without. None to judge by:
// they agree.
bool HeldOutViewsAgree(const ColourTermFit& fit, const LeafResiduals& r, double voxel_m) {
  const float half = 0.5f * static_cast<float>(voxel_m);
  double with = 0.0, without = 0.0;
  for (size_t k = 0; k < r.held_out_rgb.size(); ++k) {
    const Eigen::Vector2f uv = r.held_out_uv_m[k].cwiseMax(-half).cwiseMin(half);
    with += (r.held_out_rgb[k] - fit.offset_rgb - fit.rgb_per_m * uv).squaredNorm();
    without += r.held_out_rgb[k].squaredNorm();
  }
  return r.held_out_rgb.empty() || with < without;
}

}  // namespace

Result<size_t> FitColourTerms(const LightField& lf, const ColourTermOptions& o, Model* model) {
  if (!o.enabled) return size_t{0};
  const bool with_offset = model->appearance->AddsBackground();
  // Leaves are fitted in parallel a block at a time and their terms set in leaf order, so that
  // the fits in flight take a block's memory rather than a whole scene's (40 bytes a leaf).
  constexpr size_t kLeavesPerBlock = 64 * kLeavesPerChunk;
  std::vector<ColourTermFit> fits;
  size_t selected = 0;
  const auto fit_block = [&](size_t block_begin, size_t block_end) {
    fits.assign(block_end - block_begin, {});
    ParallelChunks(fits.size(), kLeavesPerChunk, o.threads, [&](size_t begin, size_t end, int) {
      LeafResiduals r;
      for (size_t k = begin; k < end; ++k) {
        const size_t leaf = block_begin + k;
        r.Gather(lf, *model, leaf);
        fits[k] = FitColourTerm(r.fit_rgb, r.fit_uv_m, lf.voxel_m, o, with_offset);
        fits[k].selected = fits[k].selected && HeldOutViewsAgree(fits[k], r, lf.voxel_m);
      }
    });
    for (size_t k = 0; k < fits.size(); ++k) {
      if (!fits[k].selected) continue;
      const size_t leaf = block_begin + k;
      model->surfels.SetColourTerm(leaf, fits[k].rgb_per_m);
      // Not below black: the background is also the point's colour in the PLY and in Blender.
      model->background_rgb[leaf] =
          (model->background_rgb[leaf] + fits[k].offset_rgb).cwiseMax(0.0f);
      selected += model->surfels.has_colour_term(leaf);
    }
  };
  const auto fit_range = [&](size_t range_begin, size_t range_end) {
    for (size_t begin = range_begin; begin < range_end; begin += kLeavesPerBlock)
      fit_block(begin, std::min(range_end, begin + kLeavesPerBlock));
  };
  if (Status s = lf.ForEachLeafRange(fit_range); !s.ok()) return s;
  return selected;
}

}  // namespace lumitree
