// Colour conventions: images hold linear Rec.709 radiance; metrics and PNGs use sRGB encoding.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace lumitree {

// IEC 61966-2-1 sRGB transfer function on [0, 1]; inputs are clamped first (and NaN -> 0).
inline float LinearToSrgb(float linear) {
  float x = std::isnan(linear) ? 0.0f : std::clamp(linear, 0.0f, 1.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

inline float SrgbToLinear(float srgb) {
  float x = std::clamp(srgb, 0.0f, 1.0f);
  return x <= 0.04045f ? x / 12.92f : std::pow((x + 0.055f) / 1.055f, 2.4f);
}

// The thesis's brightness (eq. 3.5): the plain channel mean, chosen there over Rec.709 luminance
// (eq. 3.6).
inline float SeedBrightness(const Eigen::Vector3f& rgb) { return rgb.sum() / 3.0f; }

inline float Rec709Luminance(const Eigen::Vector3f& rgb) {
  return 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z();
}

}  // namespace lumitree
