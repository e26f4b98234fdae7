// Synthetic leaves with known Phong parameters for the fitting tests.
#pragma once

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "appearance/phong_lobe.h"
#include "fit/observations.h"
#include "geometry/direction_map.h"

namespace lumitree::testing {

// Half-maximum angle of cos^n: cos(theta) = 0.5^(1/n).
inline double HalfWidthRad(double n) { return std::acos(std::pow(0.5, 1.0 / n)); }

inline Eigen::Vector3d Polar(double polar_rad, double azimuth_rad) {
  return {std::sin(polar_rad) * std::cos(azimuth_rad), std::sin(polar_rad) * std::sin(azimuth_rad),
          std::cos(polar_rad)};
}

struct SyntheticLeaf {
  Eigen::Vector3d background{0.2, 0.15, 0.1};
  std::vector<PhongLobe> lobes;
  double noise_sigma = 0.0;  // Gaussian, per channel
  double clip = 0.0;         // > 0: every channel clipped at this value (8-bit-style plateau)
  // Sampling: a 7 x 7 patch per lobe, spacing 0.6 half-widths, centred `patch_offset`
  // half-widths from the lobe centre (0: on it; 3: the centre lies outside the patch), plus
  // `sparse` random directions over the sphere (a ring's coverage). As in real leaves, most
  // directions see the background.
  double patch_offset = 0.0;
  int sparse = 150;
  unsigned seed = 1;

  LeafObservations Make() const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<Eigen::Vector3d> dirs;
    for (const auto& l : lobes) {
      const Eigen::Vector3d c = l.centre_dir.cast<double>();
      const DirectionFrame f = DirectionFrame::AboutAxis(c);
      const double hw = HalfWidthRad(l.exponent);
      for (int j = -3; j <= 3; ++j) {
        for (int i = -3; i <= 3; ++i) {
          const Eigen::Vector2d p((i * 0.6 + patch_offset) * hw, j * 0.6 * hw);
          dirs.push_back(f.FromDisk(p / std::numbers::pi));
        }
      }
    }
    for (int k = 0; k < sparse; ++k)
      dirs.push_back(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
    LeafObservations leaf;
    leaf.element_size = 2.0 / 64;
    const DirectionFrame seed_frame;
    for (const auto& d : dirs) {
      Observation o;
      o.dir = d;
      o.disk = seed_frame.ToDisk(d);
      Eigen::Vector3d rgb = background;
      for (const auto& l : lobes) rgb += l.Radiance(d).cast<double>();
      for (int c = 0; c < 3; ++c) rgb[c] += noise_sigma * g(rng);
      if (clip > 0.0) rgb = rgb.cwiseMin(clip);
      o.rgb = rgb.cwiseMax(0.0);
      o.weight = 1.0;
      leaf.obs.push_back(o);
    }
    PrepareObservations(leaf, BackgroundEstimator::kMedianMad);
    return leaf;
  }
};

inline PhongLobe Lobe(const Eigen::Vector3d& dir, const Eigen::Vector3d& rgb, double n) {
  PhongLobe l;
  l.centre_dir = dir.normalized().cast<float>();
  l.rgb = rgb.cast<float>();
  l.exponent = static_cast<float>(n);
  return l;
}

}  // namespace lumitree::testing
