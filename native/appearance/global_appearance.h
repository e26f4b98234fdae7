// --method global, and --method auto (README.md, "Methods"; the thesis's chapter 5, first
// proposal): highlights that are consistent across points. A few lights are shared by the whole
// scene and one specular lobe (colour, exponent, shape) by all the leaves of a material; each
// leaf stores only its normal, its material and which lights it sees. A leaf's highlight from
// light k is then centred on the light's mirror direction about its normal, wherever the cameras
// were, so highlights appear at viewing directions no train view sampled.
//
// Leaves the global model does not explain keep per-point Phong lobes (the fallback): in `auto`
// the leaves of the materials whose held-out views chose them (scene/lobe_choice.h), and in
// `global` every leaf when no light was found. A specular material may add a reflected
// environment (appearance/environment_term.h).
//
// Stored: a flags byte (1: fallback lobes, 2: leaf data, 8: the scene's environment, 16: the
// lights' penumbrae), the light and material tables (33 and 29 bytes each, and 8 more for a spot
// light's cone: type 3 came within format 5, which reads every older model as before); with flag
// 8, the scene's environment (the 8 harmonics past the constant band, 24 floats) and per material
// a byte (1: it reflects it); with flag 16, per light its PenumbraEmitter (radius, the
// rectangle's two sides and long axis: 6 floats); then per leaf, when there are lights, the normal
// (2 x int16, octahedral), the material (uint16) and the visible-light mask (uint8): 7 bytes a
// leaf; then, when present, the fallback lobes as appearance/lobe_appearance.h stores them. Flag 8
// came within format 5: a model without an environment is byte for byte what the format had, and so
// is one whose shadows measured no light (flag 16 came within format 5 too). Flag 4, each
// material's own fitted term, came before the environment was the scene's; such a model is refused
// with a line that says to reconstruct it.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "appearance/appearance.h"
#include "appearance/environment_term.h"
#include "appearance/lobe_appearance.h"
#include "appearance/normal_gradients.h"
#include "appearance/penumbra_emitter.h"
#include "appearance/specular_lobe.h"
#include "appearance/spot_cone.h"
#include "geometry/octahedral.h"

namespace lumitree {

enum class LightType : uint8_t { kPoint = 0, kDirectional = 1, kArea = 2, kSpot = 3 };

inline const char* LightTypeName(LightType t) {
  switch (t) {
    case LightType::kDirectional:
      return "directional";
    case LightType::kArea:
      return "area";
    case LightType::kSpot:
      return "spot";
    default:
      return "point";
  }
}

// A light of the scene (native/README.md, "Lights"). An area light is a flat one-sided emitter
// (Blender's area light): a disc of radius radius_m at position_m whose normal `direction`
// points the way it shines, with a flat emitter's cosine: a point at angle theta off that normal
// receives cos(theta) of the light's intensity on its axis, and sees the disc foreshortened. A
// spot light is a point light (a sphere of radius_m) that shines along `direction` within a cone
// (appearance/spot_cone.h).
struct SceneLight {
  LightType type = LightType::kPoint;
  Eigen::Vector3f position_m = Eigen::Vector3f::Zero();  // point and area lights, world, metres
  // Directional lights: unit, towards the light. Area and spot lights: unit, the way it shines.
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();
  // The light's size (appearance/specular_lobe.h), 0 for a point: a point light's sphere radius
  // or an area light's disc radius (metres), a directional light's angular radius (radians, the
  // sun's is 0.0047).
  float radius_m = 0.0f;
  float angular_radius_rad = 0.0f;
  // Spot lights: the cosine of the cone's half-angle and Blender's blend, the share of the cone
  // its rim eases over (appearance/spot_cone.h).
  float spot_cos_half_angle = 0.0f;
  float spot_blend = 0.0f;
  // The emitter its penumbrae measured, kept whether or not radius_m took its size.
  PenumbraEmitter penumbra;

  bool has_position() const { return type != LightType::kDirectional; }

  // cos of the angle between an area light's normal and the way to `point_m`; 1 for the others,
  // which shine alike every way. At or below 0 the point is behind the emitter.
  float EmissionCosineTowards(const Eigen::Vector3f& point_m) const {
    if (type != LightType::kArea) return 1.0f;
    const Eigen::Vector3f d = point_m - position_m;
    const float n = d.norm();
    return n > 0.0f ? direction.dot(d) / n : 0.0f;
  }

  // A spot light's share of its on-axis intensity towards `point_m`; 1 for the others.
  float SpotShareTowards(const Eigen::Vector3f& point_m) const {
    if (type != LightType::kSpot) return 1.0f;
    const Eigen::Vector3f d = point_m - position_m;
    const float n = d.norm();
    return n > 0.0f ? SpotConeShare(direction.dot(d) / n, spot_cos_half_angle, spot_blend) : 0.0f;
  }

  // The share of its on-axis intensity the light sends towards `point_m`: an area light's
  // emitter cosine (0 behind it), a spot's cone share, 1 for the others. At 0 the point does not
  // see the light.
  float EmittedTowards(const Eigen::Vector3f& point_m) const {
    if (type == LightType::kArea) return std::max(0.0f, EmissionCosineTowards(point_m));
    return SpotShareTowards(point_m);
  }

  // The angle the light's disc subtends from `point_m` (its half-angle, radians). An area
  // light's foreshortened disc counts as the circle of the same solid angle.
  float AngularRadiusFrom(const Eigen::Vector3f& point_m) const {
    if (type == LightType::kDirectional) return angular_radius_rad;
    if (!(radius_m > 0.0f)) return 0.0f;
    const float d = (position_m - point_m).norm();
    const float r = type == LightType::kArea
                        ? radius_m * std::sqrt(std::max(0.0f, EmissionCosineTowards(point_m)))
                        : radius_m;
    return d > r ? std::asin(r / d) : 1.5707964f;  // inside the light: a hemisphere
  }

  // What the light's highlight at `point_m` is multiplied by: EmitterWeight for an area light
  // (beta_rad its AngularRadiusFrom there, the lobe's exponent on Phong's scale), a spot's cone
  // share (its sphere is seen alike from every way), 1 for others.
  double HighlightWeightAt(const Eigen::Vector3f& point_m, double beta_rad,
                           double phong_exponent) const {
    if (type == LightType::kSpot) return static_cast<double>(SpotShareTowards(point_m));
    if (type != LightType::kArea) return 1.0;
    return EmitterWeight(static_cast<double>(EmissionCosineTowards(point_m)), beta_rad,
                         phong_exponent);
  }

  Eigen::Vector3f DirectionFrom(const Eigen::Vector3f& point_m) const {
    if (type == LightType::kDirectional) return direction;
    const Eigen::Vector3f d = position_m - point_m;
    const float n = d.norm();
    return n > 0.0f ? Eigen::Vector3f(d / n) : Eigen::Vector3f::UnitZ();
  }
};

struct SceneMaterial {
  Eigen::Vector3f specular_rgb = Eigen::Vector3f::Zero();  // linear, at the lobe's peak
  float exponent = 0.0f;                                   // 0: a diffuse material
  LobeShape shape = LobeShape::kPhong;
  Eigen::Vector3f diffuse_rgb = Eigen::Vector3f::Zero();  // mean background, for reports

  bool specular() const { return exponent >= 1.0f && specular_rgb.maxCoeff() > 0.0f; }
};

class GlobalAppearance final : public Appearance {
 public:
  static constexpr int kMaxLights = 8;
  static constexpr uint16_t kNoMaterial = 0xFFFF;
  static constexpr size_t kBytesPerLeaf = 2 * sizeof(int16_t) + sizeof(uint16_t) + sizeof(uint8_t);
  // Type, position, direction, radius, angular radius; a spot light adds its cone's two floats.
  // Specular colour, exponent, shape, diffuse.
  static constexpr size_t kBytesPerLight = sizeof(uint8_t) + 8 * sizeof(float);
  static constexpr size_t kBytesPerSpotCone = 2 * sizeof(float);
  // Flag 16: per light, its PenumbraEmitter's radius, sides and long axis.
  static constexpr size_t kBytesPerPenumbra = 6 * sizeof(float);
  static constexpr size_t kBytesPerMaterial = 7 * sizeof(float) + sizeof(uint8_t);

  GlobalAppearance(Method method, std::vector<SceneLight> lights,
                   std::vector<SceneMaterial> materials, bool with_fallback);
  // Leaves in order. `fallback_lobes` are ignored without a fallback.
  void AddLeaf(const Eigen::Vector3f& normal, uint16_t material, uint8_t visible_lights,
               const std::vector<PhongLobe>& fallback_lobes);

  // The scene's environment (appearance/environment_term.h) and, per material, whether it
  // reflects it, prefiltered by its lobe; an absent environment or no material: none.
  void SetEnvironment(const SceneEnvironment& environment, std::vector<bool> reflected_by);
  const SceneEnvironment& scene_environment() const { return scene_environment_; }
  const EnvironmentTerm* environment(size_t material) const {
    return material < environment_.size() && environment_[material].present
               ? &environment_[material]
               : nullptr;
  }

  Method method() const override { return method_; }
  // Also sizes the PLY's lobe slots, which depend on the lights each leaf faces.
  // Also fits how each leaf's normal turns across its surfel (appearance/normal_gradients.h),
  // from the leaves of its material, which RadianceAt follows.
  void AttachPositions(std::span<const Eigen::Vector3f> position_m, double voxel_m) override;
  // At the leaf's position, with its normal: what the fit and the held-out judgements use.
  Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                           const Eigen::Vector3d& dir_to_camera_in_world) const override;
  // At the hit: the normal turned across the surfel and the lights seen from that point.
  Eigen::Vector3f RadianceAt(size_t leaf, const Eigen::Vector3f& background_rgb,
                             const Eigen::Vector3d& dir_to_camera_in_world,
                             const Eigen::Vector3f& offset_m) const override;
  size_t LobeCount(size_t leaf) const override;
  size_t PayloadBytes() const override;
  void Serialize(ByteWriter& out) const override;
  static Result<std::unique_ptr<Appearance>> Deserialize(Method method, ByteReader& in,
                                                         size_t leaf_count);
  std::vector<std::string> PlyFloatNames() const override;
  void PlyFloats(size_t leaf, float* out) const override;

  const std::vector<SceneLight>& lights() const { return lights_; }
  const std::vector<SceneMaterial>& materials() const { return materials_; }
  // Leaves keep a normal, a material and their lights only where some material can show a light:
  // lights the diffuse shading alone gave (scene/shading_light_search.h) are the scene's record.
  bool has_leaf_data() const { return !lights_.empty() && !materials_.empty(); }
  // Some light's shadows measured its emitter (flag 16).
  bool has_penumbrae() const {
    return std::any_of(lights_.begin(), lights_.end(),
                       [](const SceneLight& l) { return l.penumbra.measured(); });
  }
  Eigen::Vector3f normal(size_t leaf) const { return DecodeOctahedral(normal_[leaf]); }
  uint16_t material(size_t leaf) const { return material_[leaf]; }
  uint8_t visible_lights(size_t leaf) const { return visible_[leaf]; }
  // The global lobes of the leaf as Phong lobes, for PLY export and display: exact for the
  // Phong shape and a point light; for Blinn-Phong the usual equivalent, a quarter of the
  // exponent; for a light with a size, the bell of the same half-width (it has no flat top).
  std::vector<PhongLobe> EffectiveLobes(size_t leaf) const;
  std::vector<PhongLobe> PerPointLobes(size_t leaf) const override { return EffectiveLobes(leaf); }
  void DescribeInto(nlohmann::json* info) const override;
  // For display (the PLY): the lobes with the exponent of Phong (a quarter of Blinn-Phong's) and
  // each one's flat top (appearance/specular_lobe.h, FlatTopRad; 0 for a point light), which
  // the Blender material evaluates as cos^n(max(0, theta - flat_top)).
  std::vector<PhongLobe> DisplayLobes(size_t leaf, std::vector<float>* flat_top_rad) const;
  bool UsesGlobalLobes(size_t leaf) const;

 private:
  // The scene's environment of a model file (flag 8), which some material must reflect.
  Status ReadEnvironment(ByteReader& in);
  // The lights' penumbrae of a model file (flag 16), each checked against its light's type.
  Status ReadPenumbrae(ByteReader& in);
  // The per-leaf normals, materials and light masks of a model file, checked against the lights
  // and materials already read.
  Status ReadLeafData(ByteReader& in, size_t leaves);
  // The leaf's position (the origin before AttachPositions).
  Eigen::Vector3f PositionOf(size_t leaf) const {
    return leaf < position_m_.size() ? position_m_[leaf] : Eigen::Vector3f::Zero();
  }
  // The scene's lobes and the environment of a leaf with global lobes, for the normal and the
  // point given.
  Eigen::Vector3f Shade(size_t leaf, const Eigen::Vector3f& background_rgb,
                        const Eigen::Vector3d& dir_to_camera_in_world,
                        const Eigen::Vector3f& normal, const Eigen::Vector3f& point_m) const;
  bool UsesGlobalLobesFor(uint16_t material) const {
    return material != kNoMaterial && material < materials_.size() &&
           materials_[material].specular();
  }

  Method method_;
  std::vector<SceneLight> lights_;
  std::vector<SceneMaterial> materials_;
  std::vector<Eigen::Matrix<int16_t, 2, 1>> normal_;
  std::vector<uint16_t> material_;
  std::vector<uint8_t> visible_;
  std::optional<LobeAppearance> fallback_;
  SceneEnvironment scene_environment_;
  std::vector<bool> reflects_environment_;    // per material, with the scene's environment
  std::vector<EnvironmentTerm> environment_;  // per material: the scene's, prefiltered
  std::span<const Eigen::Vector3f> position_m_;
  NormalGradients normal_gradients_;
  size_t ply_slots_ = LobeAppearance::kMinPlyLobes;  // the most display lobes of any leaf
};

}  // namespace lumitree
