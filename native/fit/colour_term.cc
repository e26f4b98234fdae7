#include "fit/colour_term.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "util/parallel.h"

namespace lumitree {
namespace {

constexpr int kTermParameters = 6;  // 3 channels x 2 tangent axes
// A point spread (standard deviation) below this fraction of the voxel along an axis fixes no
// slope along it, as for the surfel's own plane (lightfield/leaf_surface.h).
constexpr double kMinSpreadVoxels = 0.1;

double Median(std::vector<double> v) {
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Weighted least squares slope: min sum w |r - G uv|^2, over the tangent axes along which the
// samples spread (their weighted covariance about their own mean, so samples bunched off the
// leaf's centre fix no slope); along other axes the slope stays zero.
Eigen::Matrix<double, 3, 2> SolveSlope(std::span<const Eigen::Vector3f> r,
                                       std::span<const Eigen::Vector2f> uv,
                                       const std::vector<double>& w, double voxel_m) {
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 3, 2> b = Eigen::Matrix<double, 3, 2>::Zero();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0.0;
  for (size_t s = 0; s < r.size(); ++s) {
    const Eigen::Vector2d x = uv[s].cast<double>();
    a += w[s] * x * x.transpose();
    b += w[s] * r[s].cast<double>() * x.transpose();
    sum += w[s] * x;
    weight += w[s];
  }
  if (!(weight > 0.0)) return Eigen::Matrix<double, 3, 2>::Zero();
  const Eigen::Vector2d mean = sum / weight;
  const Eigen::Matrix2d spread = a / weight - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(spread);
  const double floor = (kMinSpreadVoxels * voxel_m) * (kMinSpreadVoxels * voxel_m);
  Eigen::Matrix<double, 2, Eigen::Dynamic> axes(2, 0);
  for (int k = 0; k < 2; ++k) {
    if (eig.eigenvalues()(k) > floor) {
      axes.conservativeResize(Eigen::NoChange, axes.cols() + 1);
      axes.col(axes.cols() - 1) = eig.eigenvectors().col(k);
    }
  }
  if (axes.cols() == 0) return Eigen::Matrix<double, 3, 2>::Zero();
  const Eigen::MatrixXd reduced = axes.transpose() * a * axes;
  return (b * axes) * reduced.inverse() * axes.transpose();
}

}  // namespace

ColourTermFit FitColourTerm(std::span<const Eigen::Vector3f> r, std::span<const Eigen::Vector2f> uv,
                            double voxel_m, const ColourTermOptions& o) {
  ColourTermFit fit;
  const size_t n = r.size();
  // Fewer samples than parameters per channel pair cannot select a term.
  if (n < 3) return fit;
  std::vector<double> w(n, 1.0), e(n);
  Eigen::Matrix<double, 3, 2> g = Eigen::Matrix<double, 3, 2>::Zero();
  auto update_weights = [&]() {
    for (size_t s = 0; s < n; ++s) e[s] = (r[s].cast<double>() - g * uv[s].cast<double>()).norm();
    // The median residual norm of a 3-D Gaussian is 1.538 sigma.
    const double sigma = std::max(Median(e) / 1.538, o.min_sigma);
    for (size_t s = 0; s < n; ++s)
      w[s] = e[s] <= o.huber_k * sigma    ? 1.0
             : e[s] <= o.reject_k * sigma ? o.huber_k * sigma / e[s]
                                          : 0.0;
  };
  update_weights();
  for (int it = 0; it < o.reweightings; ++it) {
    g = SolveSlope(r, uv, w, voxel_m);
    update_weights();
  }
  // The criterion compares the weighted squared residuals with and without the term, under the
  // final weights: 3n residual components, 6 more parameters.
  double sse0 = 0.0, sse1 = 0.0;
  for (size_t s = 0; s < n; ++s) {
    sse0 += w[s] * r[s].cast<double>().squaredNorm();
    sse1 += w[s] * (r[s].cast<double>() - g * uv[s].cast<double>()).squaredNorm();
  }
  const double components = 3.0 * static_cast<double>(n);
  const double floor = components * o.min_sigma * o.min_sigma;
  sse0 = std::max(sse0, floor);
  sse1 = std::max(sse1, floor);
  fit.selected = components * std::log(sse0 / sse1) > kTermParameters * std::log(components);
  if (fit.selected) fit.rgb_per_m = g.cast<float>();
  return fit;
}

Result<size_t> FitColourTerms(const LightField& lf, const ColourTermOptions& o, Model* model) {
  if (!o.enabled) return size_t{0};
  const size_t leaves = lf.leaf_count();
  std::vector<ColourTermFit> fits(leaves);
  const auto fit_range = [&](size_t range_begin, size_t range_end) {
    ParallelRanges(range_end - range_begin, o.threads, [&](size_t begin, size_t end, int) {
      std::vector<Eigen::Vector3f> residual;
      std::vector<Eigen::Vector2f> uv;
      for (size_t leaf = range_begin + begin; leaf < range_begin + end; ++leaf) {
        residual.clear();
        uv.clear();
        for (const LightFieldSample& s : lf.SamplesOf(leaf)) {
          residual.push_back(s.rgb() - model->Radiance(leaf, s.dir_to_camera().cast<double>()));
          uv.push_back(s.uv_m());
        }
        fits[leaf] = FitColourTerm(residual, uv, lf.voxel_m, o);
      }
    });
  };
  if (Status s = lf.ForEachLeafRange(fit_range); !s.ok()) return s;
  size_t selected = 0;
  for (size_t leaf = 0; leaf < leaves; ++leaf) {
    if (!fits[leaf].selected) continue;
    model->surfels.SetColourTerm(leaf, fits[leaf].rgb_per_m);
    selected += model->surfels.has_colour_term(leaf);
  }
  return selected;
}

}  // namespace lumitree
