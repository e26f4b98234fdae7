// The appearance-model interface: what a leaf looks like from a direction, beyond its background
// colour. Each --method is one implementation in its own file pair, listed with its fitter and
// reader in the method registry (methods/registry.h); storage, rendering, export and `info` go
// through this interface, so a new method touches nothing else.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <span>
#include <string>
#include <vector>

#include "appearance/method.h"
#include "appearance/phong_lobe.h"
#include "util/bytes.h"
#include "util/status.h"

namespace lumitree {

class Appearance {
 public:
  virtual ~Appearance() = default;
  virtual Method method() const = 0;

  // Linear radiance leaving `leaf` towards a camera in unit direction `dir_to_camera_in_world`,
  // given the leaf's background colour. Finite for every unit direction.
  virtual Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                                   const Eigen::Vector3d& dir_to_camera_in_world) const = 0;
  // The same at a point `offset_m` (world frame, metres) from the leaf's position on its surface,
  // as the renderer's hit: models whose terms vary across a leaf override it.
  virtual Eigen::Vector3f RadianceAt(size_t leaf, const Eigen::Vector3f& background_rgb,
                                     const Eigen::Vector3d& dir_to_camera_in_world,
                                     const Eigen::Vector3f& /*offset_m*/) const {
    return Radiance(leaf, background_rgb, dir_to_camera_in_world);
  }
  // Whether Radiance is the background colour plus terms of its own, so that adding to the
  // background adds the same to every direction's radiance (fit/colour_term.h uses that).
  virtual bool AddsBackground() const { return true; }

  // Models that need the leaves' positions (global: directions towards point lights, and the
  // normal's turn across each leaf) keep a view of the model's own; the model outlives its
  // appearance's use. `voxel_m` is the octree's leaf size.
  virtual void AttachPositions(std::span<const Eigen::Vector3f> /*position_m*/,
                               double /*voxel_m*/) {}

  // Highlights (lobes) stored for the leaf; 0 for models without lobes.
  virtual size_t LobeCount(size_t /*leaf*/) const { return 0; }
  // The leaf's highlights as Phong lobes, which seed the scene fit (scene/global_fit.h): a
  // per-point model's own lobes, a global model's effective ones; none for models without lobes.
  virtual std::vector<PhongLobe> PerPointLobes(size_t /*leaf*/) const { return {}; }
  // Adds what `lumitree info` reports beyond the common fields (a global model's lights and
  // materials); nothing by default.
  virtual void DescribeInto(nlohmann::json* /*info*/) const {}

  // For a reconstruction in parts (native/README.md, "Parts"): an empty model of the same kind
  // and settings, which AppendLeaves fills from others of that kind; null for a model that
  // cannot be put together from parts (a scene fit's, whose lights and materials span them).
  virtual std::unique_ptr<Appearance> NewEmpty() const { return nullptr; }
  // Appends leaves [begin, end) of `other`, made by NewEmpty's kind, after this model's leaves.
  virtual void AppendLeaves(const Appearance& /*other*/, size_t /*begin*/, size_t /*end*/) {}

  // Bytes this model adds to the file beyond the per-leaf position and background.
  virtual size_t PayloadBytes() const = 0;
  virtual void Serialize(ByteWriter& out) const = 0;

  // PLY export: names of the extra float columns, and one leaf's values for them.
  virtual std::vector<std::string> PlyFloatNames() const { return {}; }
  virtual void PlyFloats(size_t /*leaf*/, float* /*out*/) const {}
};

}  // namespace lumitree
