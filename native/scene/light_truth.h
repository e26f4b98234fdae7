// The capture's lights (the dataset's `lumitree.truth.lights`, as the add-on records them from
// Blender) against the lights a model estimated: which estimate each true light became, and how
// far it lies off (native/README.md, "Stages"). `lumitree info MODEL --dataset DS` prints it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "appearance/global_appearance.h"
#include "util/status.h"

namespace lumitree {

// One light of the truth block. Blender's types: POINT, SPOT, AREA, SUN.
struct TruthLight {
  std::string name;
  std::string type;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  // Where the light shines (SUN, SPOT, AREA): unit, world; the estimate's direction of a
  // directional light points the other way, towards it.
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();
  double radius_m = 0.0;              // POINT, SPOT: the sphere's radius
  double angular_diameter_rad = 0.0;  // SUN
  // SPOT: the whole cone's angle and its blend, as Blender has them.
  double spot_angle_rad = 0.0, spot_blend = 0.0;
  // AREA: Blender's shape (SQUARE, RECTANGLE, DISK, ELLIPSE) and its two edges or diameters.
  std::string shape;
  Eigen::Vector2d size_m = Eigen::Vector2d::Zero();
  // AREA: the unit way of size_m's first side (Blender's local X), world; zero where the
  // capture did not record it (datasets before it did).
  Eigen::Vector3d x_axis = Eigen::Vector3d::Zero();

  // An area light's long side's way (x_axis, or the side across it), zero without x_axis.
  Eigen::Vector3d LongAxis() const;

  // An area light's size as the radius of the disc of the same area, as the model keeps it.
  double EquivalentDiscRadius() const;
};

// The truth block's lights; "file: field: problem" where a field is missing or out of range.
Result<std::vector<TruthLight>> ReadTruthLights(const nlohmann::json& lumitree_block,
                                                const std::string& file);

// Each true light is matched, one to one, with the estimate nearest it in direction as seen from
// `centre_m` (the scene's centre), nearest pairs first. A matched point light's position error is
// also given over the true light's distance from `centre_m`; a sun's, as the angle between the
// directions. A matched area or spot light's normal (or axis) error is the angle between the way
// each shines; a matched spot gives its cone beside the true one's. Where the estimate's
// penumbrae measured its emitter (appearance/penumbra_emitter.h), the match gives that radius,
// and a measured rectangle's sides and the angle between its long side and the true one's.
// JSON: {"true", "estimated", "matched", "lights": [per true light]}.
nlohmann::json LightsAgainstTruth(std::span<const TruthLight> truth,
                                  std::span<const SceneLight> estimated,
                                  const Eigen::Vector3d& centre_m);

}  // namespace lumitree
