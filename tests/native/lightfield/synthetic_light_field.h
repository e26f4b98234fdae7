// A light field built in memory, without images: a square floor of leaves at z = 0 seen from
// rings of cameras, its colour a diffuse base plus the Phong highlight of one point light. The
// stages after BuildLightField (the fits, the scene fit, the model file) can be tested on it with
// known truth, in milliseconds.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "lightfield/light_field.h"

namespace lumitree::testing {

struct GlossyFloor {
  int leaves_per_side = 8;
  double voxel_m = 0.02;
  Eigen::Vector3d light_m{0.4, -0.3, 1.2};
  Eigen::Vector3d diffuse_rgb{0.3, 0.2, 0.1};
  Eigen::Vector3d specular_rgb{0.6, 0.6, 0.6};
  double exponent = 20.0;
  // Camera rings: elevations in degrees, azimuths per ring, distance from the origin in metres.
  std::vector<double> ring_elevation_deg{20, 35, 50, 65};
  int cameras_per_ring = 24;
  double camera_distance_m = 1.5;
  // Views for which the light stands at other_light_m instead (none by default): a scene whose
  // views disagree, to test what is decided on held-out views.
  std::function<bool(uint32_t view)> other_light_in_view;
  Eigen::Vector3d other_light_m{0.5, -0.2, 1.25};
  // Gaussian noise of this standard deviation on every channel of every sample, as a renderer's
  // few samples per pixel leave it; a fixed seed, so every run sees the same samples.
  double noise_sd = 0.0;
  // A sky reflected in the floor: this much radiance per unit of the mirror direction's x (the
  // mirror direction of a view towards d is (-d.x, -d.y, d.z)), zero by default.
  Eigen::Vector3d sky_gradient_rgb = Eigen::Vector3d::Zero();
  // Anything else the floor point `p_m` sends towards `dir_to_camera`: none by default.
  std::function<Eigen::Vector3d(const Eigen::Vector3d& p_m, const Eigen::Vector3d& dir_to_camera)>
      added_rgb;

  std::vector<Eigen::Vector3d> CameraCentres() const {
    std::vector<Eigen::Vector3d> c;
    for (size_t r = 0; r < ring_elevation_deg.size(); ++r) {
      const double el = ring_elevation_deg[r] * std::numbers::pi / 180.0;
      for (int k = 0; k < cameras_per_ring; ++k) {
        // Each ring turned by half a step against the one below, as the add-on's rings are.
        const double az = 2.0 * std::numbers::pi * (k + 0.5 * r) / cameras_per_ring;
        c.push_back(camera_distance_m * Eigen::Vector3d(std::cos(el) * std::cos(az),
                                                        std::cos(el) * std::sin(az), std::sin(el)));
      }
    }
    return c;
  }

  // The true radiance from the floor point `p_m` towards `dir_to_camera` (unit), under the light
  // at `light` (light_m by default).
  Eigen::Vector3d Radiance(const Eigen::Vector3d& p_m, const Eigen::Vector3d& dir_to_camera) const {
    return Radiance(p_m, dir_to_camera, light_m);
  }
  Eigen::Vector3d Radiance(const Eigen::Vector3d& p_m, const Eigen::Vector3d& dir_to_camera,
                           const Eigen::Vector3d& light) const {
    const Eigen::Vector3d l = (light - p_m).normalized();
    const Eigen::Vector3d mirror(-l.x(), -l.y(), l.z());  // l reflected about +Z
    const double c = std::max(0.0, mirror.dot(dir_to_camera));
    return diffuse_rgb + specular_rgb * std::pow(c, exponent) -
           sky_gradient_rgb * dir_to_camera.x() +
           (added_rgb ? added_rgb(p_m, dir_to_camera) : Eigen::Vector3d::Zero());
  }

  LightField Build() const {
    const int n = leaves_per_side;
    int levels = 0;
    while ((1 << levels) < n) ++levels;
    const Eigen::Vector3d origin(-0.5 * n * voxel_m, -0.5 * n * voxel_m, -0.5 * voxel_m);
    // Leaves in Morton order, as the octree keeps them.
    std::vector<std::pair<uint64_t, Eigen::Vector2i>> cells;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) cells.push_back({MortonEncode(i, j, 0), {i, j}});
    }
    std::sort(cells.begin(), cells.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<uint64_t> keys;
    for (const auto& c : cells) keys.push_back(c.first);
    LightField lf;
    lf.octree = Octree(OctreeGrid(origin, voxel_m, levels), keys);
    lf.voxel_m = voxel_m;
    const std::vector<Eigen::Vector3d> cameras = CameraCentres();
    lf.views = cameras.size();
    lf.leaf_offset.push_back(0);
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0.0, noise_sd > 0.0 ? noise_sd : 1.0);
    const auto noisy = [&](Eigen::Vector3d c) {
      if (noise_sd > 0.0) c += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      return c.cwiseMax(0.0);
    };
    for (const auto& [key, ij] : cells) {
      const Eigen::Vector3d p = lf.octree.grid().CellCentre(key);
      for (size_t v = 0; v < cameras.size(); ++v) {
        const Eigen::Vector3d d = (cameras[v] - p).normalized();
        const bool other = other_light_in_view && other_light_in_view(static_cast<uint32_t>(v));
        lf.samples.emplace_back(
            noisy(Radiance(p, d, other ? other_light_m : light_m)).cast<float>(), d.cast<float>(),
            static_cast<uint32_t>(v));
      }
      lf.leaf_offset.push_back(lf.samples.size());
      lf.leaf_position_m.push_back(p.cast<float>());
      LeafSurface surface;
      const float half = static_cast<float>(0.5 * voxel_m);
      surface.extent_m = Eigen::Vector4f(-half, half, -half, half);
      lf.leaf_surface.push_back(surface);
      lf.neighbourhood_normals.normal.push_back(Eigen::Vector3f::UnitZ());
      lf.neighbourhood_normals.source.push_back(NormalSource::kPlane);
    }
    return lf;
  }
};

}  // namespace lumitree::testing
