#include "scene/light_truth.h"

#include <gtest/gtest.h>

#include <cmath>

namespace lumitree {
namespace {

// A truth block as the add-on writes it (blender_addon/lumitree/capture.py).
nlohmann::json Block() {
  return nlohmann::json::parse(R"({"truth": {"lights": [
    {"name": "key", "type": "POINT", "position": [2.0, -3.0, 4.0], "radius_m": 0.1},
    {"name": "sun", "type": "SUN", "position": [0.0, 0.0, 10.0], "direction": [0.0, 0.0, -1.0],
     "angular_diameter_rad": 0.00925}]}})");
}

SceneLight Point(float x, float y, float z) {
  SceneLight l;
  l.position_m = {x, y, z};
  return l;
}

SceneLight Directional(const Eigen::Vector3f& towards) {
  SceneLight l;
  l.type = LightType::kDirectional;
  l.direction = towards.normalized();
  return l;
}

TEST(LightTruth, ReadsTheAddOnsBlock) {
  const auto truth = ReadTruthLights(Block(), "transforms.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  ASSERT_EQ(truth.value().size(), 2u);
  EXPECT_EQ(truth.value()[0].type, "POINT");
  EXPECT_DOUBLE_EQ(truth.value()[0].radius_m, 0.1);
  EXPECT_EQ(truth.value()[1].type, "SUN");
  EXPECT_NEAR(truth.value()[1].direction.z(), -1.0, 1e-12);
}

TEST(LightTruth, BadFieldsNameTheFileAndTheField) {
  nlohmann::json b = Block();
  b["truth"]["lights"][1]["type"] = "LASER";
  auto r = ReadTruthLights(b, "DS/transforms.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("DS/transforms.json: lumitree.truth.lights[1]"),
            std::string::npos)
      << r.status().message();
  b = Block();
  b["truth"]["lights"][0]["position"] = {1.0, 2.0};
  r = ReadTruthLights(b, "t.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("position"), std::string::npos) << r.status().message();
  b = Block();
  b["truth"]["lights"][1]["direction"] = {0.0, 0.0, 0.0};
  EXPECT_FALSE(ReadTruthLights(b, "t.json").ok());
  EXPECT_FALSE(ReadTruthLights(nlohmann::json::object(), "t.json").ok());
}

// Each true light takes the estimate nearest it in direction, one to one: the sun the
// directional light even though it is listed first, and the point light the point nearest it.
TEST(LightTruth, MatchesNearestInDirectionOneToOne) {
  const auto truth = ReadTruthLights(Block(), "t.json").value();
  const Eigen::Vector3d centre(0.0, 0.0, 0.0);
  const std::vector<SceneLight> estimated = {Directional({0.01f, 0.0f, 1.0f}),
                                             Point(2.1f, -3.0f, 4.0f), Point(-3.0f, 2.0f, 3.0f)};
  const nlohmann::json j = LightsAgainstTruth(truth, estimated, centre);
  EXPECT_EQ(j["true"], 2);
  EXPECT_EQ(j["estimated"], 3);
  EXPECT_EQ(j["matched"], 2);
  const nlohmann::json& key = j["lights"][0]["match"];
  EXPECT_EQ(key["estimate"], 1);
  EXPECT_NEAR(key["position_error_m"].get<double>(), 0.1, 1e-6);
  EXPECT_NEAR(key["relative_position_error"].get<double>(), 0.1 / std::sqrt(29.0), 1e-6);
  const nlohmann::json& sun = j["lights"][1]["match"];
  EXPECT_EQ(sun["estimate"], 0);
  EXPECT_EQ(sun["estimated_type"], "directional");
  EXPECT_NEAR(sun["direction_error_deg"].get<double>(), std::atan(0.01) * 180.0 / M_PI, 1e-4);
  EXPECT_FALSE(sun.contains("position_error_m"));
}

// An area light's shape and size come through, as the disc of the same area the model keeps;
// an area estimate's normal is held to the way the true one shines.
TEST(LightTruth, AnAreaLightHasItsSizeAndItsNormalIsJudged) {
  const nlohmann::json b = nlohmann::json::parse(R"({"truth": {"lights": [
    {"name": "softbox", "type": "AREA", "position": [-2.0, -2.5, 2.8],
     "direction": [0.0, 0.0, -1.0], "shape": "RECTANGLE", "size_m": [1.2, 0.6]},
    {"name": "disc", "type": "AREA", "position": [2.0, 2.0, 3.0],
     "direction": [0.0, -1.0, 0.0], "shape": "DISK", "size_m": [0.5, 0.5]}]}})");
  const auto truth = ReadTruthLights(b, "t.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  EXPECT_NEAR(truth.value()[0].EquivalentDiscRadius(), std::sqrt(0.72 / M_PI), 1e-9);
  EXPECT_NEAR(truth.value()[1].EquivalentDiscRadius(), 0.25, 1e-9);
  SceneLight area = Point(-2.0f, -2.5f, 2.9f);
  area.type = LightType::kArea;
  area.direction = Eigen::Vector3f(0.0f, std::sin(0.05f), -std::cos(0.05f));
  const std::vector<SceneLight> estimated = {area};
  const nlohmann::json j = LightsAgainstTruth(truth.value(), estimated, Eigen::Vector3d::Zero());
  const nlohmann::json& m = j["lights"][0]["match"];
  EXPECT_EQ(m["estimated_type"], "area");
  EXPECT_NEAR(m["normal_error_deg"].get<double>(), 0.05 * 180.0 / M_PI, 1e-3);
  EXPECT_NEAR(m["position_error_m"].get<double>(), 0.1, 1e-5);
  EXPECT_EQ(j["lights"][0]["shape"], "RECTANGLE");
  EXPECT_NEAR(j["lights"][0]["radius_m"].get<double>(), std::sqrt(0.72 / M_PI), 1e-9);
  nlohmann::json bad = b;
  bad["truth"]["lights"][0]["size_m"] = {1.2};
  auto r = ReadTruthLights(bad, "t.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("lumitree.truth.lights[0].size_m"), std::string::npos)
      << r.status().message();
  bad = b;
  bad["truth"]["lights"][1]["shape"] = "STAR";
  EXPECT_FALSE(ReadTruthLights(bad, "t.json").ok());
}

// What the estimate's penumbrae measured is reported beside the truth: the disc's radius, and a
// rectangle's sides and the angle of its long side off the true long side's line (here the
// capture's y side: size_m's second is the longer, so the long side runs across x_axis).
TEST(LightTruth, AMeasuredRectangleIsHeldToTheTrueLongSide) {
  const nlohmann::json b = nlohmann::json::parse(R"({"truth": {"lights": [
    {"name": "softbox", "type": "AREA", "position": [0.0, 0.0, 3.0],
     "direction": [0.0, 0.0, -1.0], "shape": "RECTANGLE", "size_m": [0.6, 1.2],
     "x_axis": [2.0, 0.0, 0.0]}]}})");
  const auto truth = ReadTruthLights(b, "t.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  EXPECT_NEAR(truth.value()[0].x_axis.norm(), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(truth.value()[0].LongAxis().y()), 1.0, 1e-12);
  SceneLight area = Point(0.0f, 0.0f, 3.0f);
  area.type = LightType::kArea;
  area.direction = -Eigen::Vector3f::UnitZ();
  const std::vector<SceneLight> unmeasured = {area};
  const nlohmann::json plain =
      LightsAgainstTruth(truth.value(), unmeasured, Eigen::Vector3d::Zero());
  EXPECT_FALSE(plain["lights"][0]["match"].contains("estimated_penumbra_radius_m"));
  EXPECT_EQ(plain["lights"][0]["x_axis"][0], 1.0);
  // Turned 10 degrees past the true long side, and pointing the other way along the line.
  area.penumbra.radius_m = 0.5f;
  area.penumbra.long_m = 1.3f;
  area.penumbra.short_m = 0.6f;
  const float turn = static_cast<float>(M_PI / 18.0);
  area.penumbra.long_axis = Eigen::Vector3f(std::sin(turn), -std::cos(turn), 0.0f);
  const std::vector<SceneLight> estimated = {area};
  const nlohmann::json j = LightsAgainstTruth(truth.value(), estimated, Eigen::Vector3d::Zero());
  const nlohmann::json& m = j["lights"][0]["match"];
  EXPECT_NEAR(m["estimated_penumbra_radius_m"].get<double>(), 0.5, 1e-7);
  EXPECT_NEAR(m["estimated_penumbra_size_m"][0].get<double>(), 1.3, 1e-6);
  EXPECT_NEAR(m["penumbra_long_axis_error_deg"].get<double>(), 10.0, 1e-4);
  nlohmann::json bad = b;
  bad["truth"]["lights"][0]["x_axis"] = {0.0, 0.0, 0.0};
  const auto r = ReadTruthLights(bad, "t.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("lumitree.truth.lights[0].x_axis"), std::string::npos)
      << r.status().message();
}

// A spot's cone is read and reported beside the estimate's; its axis is judged as a normal.
TEST(LightTruth, ASpotLightHasItsConeAndItsAxisIsJudged) {
  const nlohmann::json b = nlohmann::json::parse(R"({"truth": {"lights": [
    {"name": "spot", "type": "SPOT", "position": [-1.8, -1.6, 3.6], "radius_m": 0.05,
     "direction": [0.0, 0.0, -1.0], "spot_angle_rad": 0.8727, "spot_blend": 0.15}]}})");
  const auto truth = ReadTruthLights(b, "t.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  EXPECT_DOUBLE_EQ(truth.value()[0].spot_angle_rad, 0.8727);
  EXPECT_DOUBLE_EQ(truth.value()[0].spot_blend, 0.15);
  SceneLight spot = Point(-1.8f, -1.6f, 3.5f);
  spot.type = LightType::kSpot;
  spot.direction = Eigen::Vector3f(0.0f, std::sin(0.02f), -std::cos(0.02f));
  spot.spot_cos_half_angle = std::cos(0.45f);
  spot.spot_blend = 0.2f;
  const std::vector<SceneLight> estimated = {spot};
  const nlohmann::json j = LightsAgainstTruth(truth.value(), estimated, Eigen::Vector3d::Zero());
  const nlohmann::json& m = j["lights"][0]["match"];
  EXPECT_EQ(m["estimated_type"], "spot");
  EXPECT_NEAR(m["normal_error_deg"].get<double>(), 0.02 * 180.0 / M_PI, 1e-3);
  EXPECT_NEAR(m["estimated_spot_angle_rad"].get<double>(), 0.9, 1e-6);
  EXPECT_NEAR(m["estimated_spot_blend"].get<double>(), 0.2, 1e-6);
  EXPECT_NEAR(j["lights"][0]["spot_angle_rad"].get<double>(), 0.8727, 1e-12);
  for (const char* field : {"spot_angle_rad", "spot_blend"}) {
    nlohmann::json bad = b;
    bad["truth"]["lights"][0].erase(field);
    auto r = ReadTruthLights(bad, "t.json");
    ASSERT_FALSE(r.ok()) << field;
    EXPECT_NE(r.status().message().find(std::string("lumitree.truth.lights[0].") + field),
              std::string::npos)
        << r.status().message();
  }
  nlohmann::json wide = b;
  wide["truth"]["lights"][0]["spot_blend"] = 1.5;
  EXPECT_FALSE(ReadTruthLights(wide, "t.json").ok());
}

TEST(LightTruth, AMissedLightHasNoMatch) {
  const auto truth = ReadTruthLights(Block(), "t.json").value();
  const nlohmann::json none = LightsAgainstTruth(truth, {}, Eigen::Vector3d::Zero());
  EXPECT_EQ(none["matched"], 0);
  EXPECT_TRUE(none["lights"][0]["match"].is_null());
  const std::vector<SceneLight> one = {Point(2.0f, -3.0f, 4.0f)};
  const nlohmann::json j = LightsAgainstTruth(truth, one, Eigen::Vector3d::Zero());
  EXPECT_EQ(j["matched"], 1);
  EXPECT_EQ(j["lights"][0]["match"]["estimate"], 0);
  EXPECT_NEAR(j["lights"][0]["match"]["position_error_m"].get<double>(), 0.0, 1e-6);
  EXPECT_TRUE(j["lights"][1]["match"].is_null());
}

}  // namespace
}  // namespace lumitree
