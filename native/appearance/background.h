// The background (diffuse) colour of a leaf (the thesis, §3.2.1): the colour its samples show where
// no highlight is. Two estimators, selectable with --background:
//
// * kSeedStdDev, the thesis's equations 3.1-3.4: channel-wise mean and standard deviation, drop the
//   outliers, average the rest. Its formulas have two slips (native/README.md, "Numerics") that we
//   fix: the means divide by n (the thesis writes n - 1), and f in eq. 3.3 keeps the inliers
//   (|avg - col| <= dev) where the thesis's f keeps the outliers; the second mean divides by the
//   number of inliers.
// * kMedianMad, robust: the channel-wise median, then the mean of the samples within 3 scaled
//   MADs of it. A highlight or anti-aliasing outliers covering less than half of the samples do
//   not move it, where they pull the thesis's mean (the thesis, chapter 5: "the detected color is
//   always much more intense"). tests/native/appearance/background_test.cc measures the two.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string_view>

namespace lumitree {

enum class BackgroundEstimator : uint32_t { kSeedStdDev = 0, kMedianMad = 1 };

std::string_view BackgroundEstimatorName(BackgroundEstimator e);
std::optional<BackgroundEstimator> ParseBackgroundEstimator(std::string_view name);

// Both return zero for no colours.
Eigen::Vector3f BackgroundSeedStdDev(std::span<const Eigen::Vector3f> colours);
Eigen::Vector3f BackgroundMedianMad(std::span<const Eigen::Vector3f> colours);
Eigen::Vector3f EstimateBackground(std::span<const Eigen::Vector3f> colours,
                                   BackgroundEstimator estimator);

}  // namespace lumitree
