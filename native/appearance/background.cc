#include "appearance/background.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace lumitree {

std::string_view BackgroundEstimatorName(BackgroundEstimator e) {
  return e == BackgroundEstimator::kSeedStdDev ? "seed-stddev" : "median-mad";
}

std::optional<BackgroundEstimator> ParseBackgroundEstimator(std::string_view name) {
  if (name == "seed-stddev") return BackgroundEstimator::kSeedStdDev;
  if (name == "median-mad") return BackgroundEstimator::kMedianMad;
  return std::nullopt;
}

Eigen::Vector3f BackgroundSeedStdDev(std::span<const Eigen::Vector3f> colours) {
  const size_t n = colours.size();
  if (n == 0) return Eigen::Vector3f::Zero();
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) {
    double mean = 0.0;
    for (const auto& col : colours) mean += col[c];
    mean /= static_cast<double>(n);  // eq. 3.1, divided by n: the thesis's n - 1 is a slip
    double var = 0.0;
    for (const auto& col : colours) var += (col[c] - mean) * (col[c] - mean);
    // eq. 3.2 with Bessel's n - 1 (here n - 1 is right: a sample standard deviation); n = 1 -> 0.
    const double dev = n > 1 ? std::sqrt(var / static_cast<double>(n - 1)) : 0.0;
    double kept = 0.0;
    size_t count = 0;
    for (const auto& col : colours) {
      if (std::abs(col[c] - mean) <= dev) {  // eq. 3.3 intended: keep the inliers
        kept += col[c];
        ++count;
      }
    }
    // eq. 3.4 averaged over the inliers. count is 0 only if every sample lies outside one standard
    // deviation, which needs n >= 2 and equal halves at two values; the mean is then the answer.
    out[c] = static_cast<float>(count > 0 ? kept / static_cast<double>(count) : mean);
  }
  return out;
}

Eigen::Vector3f BackgroundMedianMad(std::span<const Eigen::Vector3f> colours) {
  const size_t n = colours.size();
  if (n == 0) return Eigen::Vector3f::Zero();
  // Every leaf's background is estimated, several times by some methods: the scratch is kept
  // per thread.
  thread_local std::vector<float> v, dev;
  v.resize(n);
  dev.resize(n);
  auto median = [](std::vector<float>& x) {
    const size_t half = x.size() / 2;
    std::nth_element(x.begin(), x.begin() + half, x.end());
    float m = x[half];
    if (x.size() % 2 == 0) m = 0.5f * (m + *std::max_element(x.begin(), x.begin() + half));
    return m;
  };
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) {
    for (size_t i = 0; i < n; ++i) v[i] = colours[i][c];
    const float med = median(v);
    for (size_t i = 0; i < n; ++i) dev[i] = std::abs(colours[i][c] - med);
    // 1.4826 scales the MAD to a standard deviation for Gaussian noise; 3 of those is the usual
    // outlier fence. A zero MAD (over half the samples equal) keeps exactly the equal ones.
    const float fence = 3.0f * 1.4826f * median(dev);
    double kept = 0.0;
    size_t count = 0;
    for (size_t i = 0; i < n; ++i) {
      if (std::abs(colours[i][c] - med) <= fence) {
        kept += colours[i][c];
        ++count;
      }
    }
    out[c] = static_cast<float>(kept / static_cast<double>(count));  // the median itself is kept
  }
  return out;
}

Eigen::Vector3f EstimateBackground(std::span<const Eigen::Vector3f> colours,
                                   BackgroundEstimator estimator) {
  return estimator == BackgroundEstimator::kSeedStdDev ? BackgroundSeedStdDev(colours)
                                                       : BackgroundMedianMad(colours);
}

}  // namespace lumitree
