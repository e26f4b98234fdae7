#include "appearance/global_appearance.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstring>
#include <string>

namespace lumitree {
namespace {

// A one-leaf global payload read back.
Result<std::unique_ptr<Appearance>> ReadPayload(const std::string& bytes) {
  ByteReader r(bytes);
  return GlobalAppearance::Deserialize(Method::kGlobal, r, 1);
}

// One leaf at the origin with normal +Z, a point light up and to the side: the highlight peaks at
// the light's mirror direction, is its material's colour there, and is gone in the shadow.
class GlobalAppearanceTest : public ::testing::Test {
 protected:
  GlobalAppearance Make(LobeShape shape, uint8_t visible) {
    SceneLight light;
    light.position_m = Eigen::Vector3f(3.0f, 0.0f, 4.0f);  // direction (0.6, 0, 0.8)
    SceneMaterial m;
    m.specular_rgb = Eigen::Vector3f(0.5f, 0.25f, 1.0f);
    m.exponent = 200.0f;
    m.shape = shape;
    GlobalAppearance a(Method::kGlobal, {light}, {m}, false);
    a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, visible, {});
    a.AttachPositions(position_, 0.1);
    return a;
  }
  std::vector<Eigen::Vector3f> position_{Eigen::Vector3f::Zero()};
  Eigen::Vector3f bg_{0.1f, 0.1f, 0.1f};
};

TEST_F(GlobalAppearanceTest, PhongPeaksAtTheMirrorDirectionWithTheMaterialColour) {
  const GlobalAppearance a = Make(LobeShape::kPhong, 1);
  const Eigen::Vector3d mirror(-0.6, 0.0, 0.8);
  EXPECT_TRUE(a.Radiance(0, bg_, mirror).isApprox(bg_ + Eigen::Vector3f(0.5f, 0.25f, 1.0f), 1e-5f));
  // 10 degrees off the peak, cos(10 deg)^200 = 0.047.
  const double t = 10.0 * M_PI / 180.0, base = std::atan2(0.8, -0.6);
  const Eigen::Vector3d off(std::cos(base + t), 0.0, std::sin(base + t));
  EXPECT_NEAR(a.Radiance(0, bg_, off).z() - 0.1f, std::pow(std::cos(t), 200.0), 1e-4);
  ASSERT_EQ(a.EffectiveLobes(0).size(), 1u);
  EXPECT_TRUE(a.EffectiveLobes(0)[0].centre_dir.isApprox(mirror.cast<float>(), 1e-5f));
}

TEST_F(GlobalAppearanceTest, BlinnPhongPeaksThereToo) {
  const GlobalAppearance a = Make(LobeShape::kBlinnPhong, 1);
  EXPECT_TRUE(a.Radiance(0, bg_, Eigen::Vector3d(-0.6, 0.0, 0.8))
                  .isApprox(bg_ + Eigen::Vector3f(0.5f, 0.25f, 1.0f), 1e-5f));
}

// The microfacet lobe at its mirror direction is its colour times masking, Fresnel and 1 / n.v
// there (37 degrees off the normal), and the display's bell (the PLY's lobe) is as high.
TEST_F(GlobalAppearanceTest, AMicrofacetLobesDisplayIsAsHighAsItsMirrorDirection) {
  const GlobalAppearance a = Make(LobeShape::kMicrofacet, 1);
  const Eigen::Vector3d mirror(-0.6, 0.0, 0.8), light(0.6, 0.0, 0.8);
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  const double height =
      SpecularFalloff(LobeShape::kMicrofacet, n.data(), light.data(), mirror.data(), 200.0, 0.0);
  EXPECT_GT(height, 1.0);  // Fresnel and 1 / n.v outweigh the masking at 37 degrees
  const Eigen::Vector3f lobe = a.Radiance(0, bg_, mirror) - bg_;
  EXPECT_TRUE(lobe.isApprox(height * Eigen::Vector3f(0.5f, 0.25f, 1.0f), 1e-5f)) << lobe;
  ASSERT_EQ(a.EffectiveLobes(0).size(), 1u);
  EXPECT_TRUE(a.EffectiveLobes(0)[0].rgb.isApprox(lobe, 1e-5f)) << a.EffectiveLobes(0)[0].rgb;
  EXPECT_EQ(a.EffectiveLobes(0)[0].exponent, 50.0f);  // a quarter, as for the other half vectors
}

TEST_F(GlobalAppearanceTest, ShadowedOrBackFacingGivesTheBackground) {
  const GlobalAppearance shadowed = Make(LobeShape::kPhong, 0);
  EXPECT_EQ(shadowed.Radiance(0, bg_, Eigen::Vector3d(-0.6, 0.0, 0.8)), bg_);
  EXPECT_TRUE(shadowed.EffectiveLobes(0).empty());
  const GlobalAppearance lit = Make(LobeShape::kPhong, 1);
  EXPECT_EQ(lit.Radiance(0, bg_, Eigen::Vector3d(0.0, 0.0, -1.0)), bg_);  // viewer below
}

// On a curved surface the hit's own normal moves the highlight within a leaf: leaves on a
// sphere's cap (radius 0.5 m, 0.05 m apart) with a directional light straight above. At the
// centre leaf, a view straight down sees the peak at the leaf's position; at an offset of 0.02 m
// the normal there has turned by 2.3 degrees, the mirror direction by twice that, and the view
// straight down is off the peak by as much.
TEST(GlobalAppearance, RadianceAtFollowsTheNormalAcrossTheLeaf) {
  SceneLight sun;
  sun.type = LightType::kDirectional;
  sun.direction = Eigen::Vector3f::UnitZ();
  SceneMaterial m;
  m.specular_rgb = Eigen::Vector3f::Ones();
  m.exponent = 1000.0f;
  GlobalAppearance a(Method::kGlobal, {sun}, {m}, false);
  std::vector<Eigen::Vector3f> position;
  const float radius = 0.5f, spacing = 0.05f;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      const float x = i * spacing, y = j * spacing;
      const Eigen::Vector3f n(x / radius, y / radius,
                              std::sqrt(1 - (x * x + y * y) / (radius * radius)));
      position.push_back(radius * n);
      a.AddLeaf(n, 0, 1, {});
    }
  }
  a.AttachPositions(position, spacing);
  const size_t centre = 12;
  const Eigen::Vector3f bg = Eigen::Vector3f::Zero();
  const Eigen::Vector3d down_view = Eigen::Vector3d::UnitZ();  // towards a camera above
  EXPECT_NEAR(a.RadianceAt(centre, bg, down_view, Eigen::Vector3f::Zero()).x(),
              a.Radiance(centre, bg, down_view).x(), 1e-6);
  EXPECT_NEAR(a.Radiance(centre, bg, down_view).x(), 1.0, 1e-5);
  const Eigen::Vector3f offset(0.02f, 0.0f, 0.0f);
  const double turn = 2.0 * std::asin(0.02 / 0.5);  // the mirror direction turns by twice
  EXPECT_NEAR(a.RadianceAt(centre, bg, down_view, offset).x(), std::pow(std::cos(turn), 1000.0),
              0.01);
  // The view along the turned mirror direction sees the peak again.
  const Eigen::Vector3d turned(std::sin(turn), 0.0, std::cos(turn));
  EXPECT_NEAR(a.RadianceAt(centre, bg, turned, offset).x(), 1.0, 0.01);
}

// A reflected environment adds its harmonics at the view's mirror direction, for the leaves of
// its material only; a material without one, or a model with none, adds nothing.
TEST_F(GlobalAppearanceTest, AReflectedEnvironmentAddsItsHarmonicsAtTheMirrorDirection) {
  GlobalAppearance a = Make(LobeShape::kPhong, 0);  // shadowed: the light adds nothing
  SceneEnvironment env;
  env.present = true;
  env.sh_rgb[2] = Eigen::Vector3f(0.2f, 0.1f, 0.0f);  // Y_1,0 = 0.4886 z
  a.SetEnvironment(env, {true});
  ASSERT_NE(a.environment(0), nullptr);
  // Band 1 through Phong's cos^200: 2 pi / (n + 2), times the specular colour (0.5, 0.25, 1).
  const float lambda1 = static_cast<float>(2.0 * M_PI / 202.0);
  const Eigen::Vector3d v = Eigen::Vector3d(0.6, 0.0, 0.8);  // mirror direction (-0.6, 0, 0.8)
  const Eigen::Vector3f expected =
      bg_ + lambda1 * 0.4886025f * 0.8f * Eigen::Vector3f(0.5f * 0.2f, 0.25f * 0.1f, 0.0f);
  EXPECT_TRUE(a.Radiance(0, bg_, v).isApprox(expected, 1e-5f)) << a.Radiance(0, bg_, v);
  a.SetEnvironment(env, {false});  // no material reflects it: none kept
  EXPECT_EQ(a.environment(0), nullptr);
  EXPECT_EQ(a.Radiance(0, bg_, v), bg_);
  a.SetEnvironment(SceneEnvironment{}, {true});  // no environment
  EXPECT_EQ(a.environment(0), nullptr);
}

// The scene's environment is stored once, with a byte per material, and read back prefiltered as
// it was; a model whose materials each had their own term (flag 4, an earlier build) and one
// whose environment no material reflects are refused, each with one line.
TEST_F(GlobalAppearanceTest, TheScenesEnvironmentRoundTripsAndOlderOrEmptyOnesAreRefused) {
  GlobalAppearance a = Make(LobeShape::kGgx, 1);
  SceneEnvironment env;
  env.present = true;
  for (int k = 1; k < kEnvironmentCoefficients; ++k)
    env.sh_rgb[k] = Eigen::Vector3f(0.01f * k, -0.02f, 0.03f);
  a.SetEnvironment(env, {true});
  ByteWriter w;
  a.Serialize(w);
  EXPECT_EQ(w.bytes().size(), a.PayloadBytes());
  const auto back = ReadPayload(w.bytes());
  ASSERT_TRUE(back.ok()) << back.message();
  const auto& b = static_cast<const GlobalAppearance&>(*back.value());
  ASSERT_NE(b.environment(0), nullptr);
  for (int k = 0; k < kEnvironmentCoefficients; ++k) {
    EXPECT_EQ(b.scene_environment().sh_rgb[k], env.sh_rgb[k]) << k;
    EXPECT_EQ(b.environment(0)->sh_rgb[k], a.environment(0)->sh_rgb[k]) << k;
  }
  std::string older = w.bytes();
  older[0] = static_cast<char>((older[0] & ~8) | 4);
  const auto refused = ReadPayload(older);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("reconstruct the model again"), std::string::npos)
      << refused.message();
  // The material byte follows the 24 floats after the light and material tables.
  std::string unreflected = w.bytes();
  const size_t flag_at = 4 + GlobalAppearance::kBytesPerLight +
                         GlobalAppearance::kBytesPerMaterial + 24 * sizeof(float);
  ASSERT_EQ(unreflected[flag_at], 1);
  unreflected[flag_at] = 0;
  const auto empty = ReadPayload(unreflected);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.message().find("no material reflects"), std::string::npos) << empty.message();
}

// An area light above the leaf, at (3, 0, 4) like the point light: its highlight is the point
// light's times the emitter's weight (EmitterWeight) and is gone behind the emitter. Facing the
// leaf head-on the weight is 1; turned 60 degrees away it is between cos 60 = 0.5 (a broad lobe
// gathers the light's intensity) and 1 (a mirror sees the disc's radiance).
TEST_F(GlobalAppearanceTest, AnAreaLightsHighlightFollowsItsEmittersCosine) {
  const Eigen::Vector3d mirror(-0.6, 0.0, 0.8);
  const Eigen::Vector3f to_leaf = -Eigen::Vector3f(0.6f, 0.0f, 0.8f);
  const auto peak = [&](const Eigen::Vector3f& facing, float radius_m) {
    SceneLight light;
    light.type = LightType::kArea;
    light.position_m = Eigen::Vector3f(3.0f, 0.0f, 4.0f);
    light.direction = facing.normalized();
    light.radius_m = radius_m;
    SceneMaterial m;
    m.specular_rgb = Eigen::Vector3f(1.0f, 1.0f, 1.0f);
    m.exponent = 200.0f;
    GlobalAppearance a(Method::kGlobal, {light}, {m}, false);
    a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 1, {});
    a.AttachPositions(position_, 0.1);
    return a.Radiance(0, bg_, mirror).x() - bg_.x();
  };
  EXPECT_NEAR(peak(to_leaf, 0.0f), 1.0f, 1e-5f);
  const Eigen::Vector3f turned =
      Eigen::AngleAxisf(static_cast<float>(M_PI / 3.0), Eigen::Vector3f::UnitY()) * to_leaf;
  EXPECT_NEAR(peak(turned, 0.0f), 0.5f, 1e-5f);  // no disc: the intensity's cosine
  // A 0.5 m disc 5 m away (beta 0.1 rad) against the lobe's 1/sqrt(200): s = 0.67 of the way to 1.
  const double b2 = std::pow(std::asin(0.5 * std::sqrt(0.5) / 5.0), 2.0);
  const double sharp = b2 / (b2 + 1.0 / 200.0);
  EXPECT_NEAR(peak(turned, 0.5f), sharp + (1.0 - sharp) * 0.5, 1e-4);
  EXPECT_EQ(peak(-to_leaf, 0.5f), 0.0f);  // behind the emitter
}

TEST(EmitterWeight, OneForOtherLightsZeroBehindAndBetweenCosineAndOne) {
  EXPECT_EQ(EmitterWeight(1.0, 0.1, 100.0), 1.0);
  EXPECT_EQ(EmitterWeight(0.0, 0.1, 100.0), 0.0);
  EXPECT_EQ(EmitterWeight(-0.3, 0.1, 100.0), 0.0);
  EXPECT_NEAR(EmitterWeight(0.4, 0.0, 100.0), 0.4, 1e-12);  // a point's lobe: the cosine
  // A near-mirror: nearly the radiance (s = 0.04 / (0.04 + 1e-4), the weight 0.9985).
  EXPECT_NEAR(EmitterWeight(0.4, 0.2, 1e4), 1.0, 2e-3);
  for (double c = 0.05; c < 1.0; c += 0.1) {
    const double w = EmitterWeight(c, 0.05, 300.0);
    EXPECT_GT(w, c);
    EXPECT_LT(w, 1.0);
  }
}

// An area light round-trips through the model file (its normal in the direction slot); a type
// past the known ones, or an area light whose normal is not unit, is refused.
TEST(GlobalAppearance, AnAreaLightRoundTripsAndABadOneIsRefused) {
  SceneLight light;
  light.type = LightType::kArea;
  light.position_m = Eigen::Vector3f(-2.0f, -2.5f, 2.8f);
  light.direction = Eigen::Vector3f(0.5f, 0.6f, -0.6f).normalized();
  light.radius_m = 0.3f;
  SceneMaterial m;
  m.specular_rgb = Eigen::Vector3f(1.0f, 1.0f, 1.0f);
  m.exponent = 100.0f;
  GlobalAppearance a(Method::kGlobal, {light}, {m}, false);
  a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 1, {});
  ByteWriter w;
  a.Serialize(w);
  const auto back = ReadPayload(w.bytes());
  ASSERT_TRUE(back.ok()) << back.message();
  const SceneLight& b = static_cast<const GlobalAppearance&>(*back.value()).lights()[0];
  EXPECT_EQ(b.type, LightType::kArea);
  EXPECT_EQ(b.direction, light.direction);
  EXPECT_EQ(b.radius_m, 0.3f);
  std::string unknown = w.bytes();
  unknown[4] = 4;  // the first light's type byte, after the flags, count and material count
  EXPECT_FALSE(ReadPayload(unknown).ok());
  std::string unnormal = w.bytes();
  const float twice = 2.0f * light.direction.x();
  std::memcpy(&unnormal[5 + 3 * sizeof(float)], &twice, sizeof(float));
  EXPECT_FALSE(ReadPayload(unnormal).ok());
}

// A spot light keeps its cone through the model file (8 bytes past the other lights' 33), and a
// cone past a half-space or a blend past 1 is refused. Its highlight is the point light's times
// the cone's share: full on the axis, Cycles' cosine inside, nothing outside.
TEST(GlobalAppearance, ASpotLightRoundTripsAndWeighsItsHighlightsByItsCone) {
  SceneLight light;
  light.type = LightType::kSpot;
  light.position_m = Eigen::Vector3f(0.0f, 0.0f, 4.0f);
  light.direction = -Eigen::Vector3f::UnitZ();
  light.spot_cos_half_angle = std::cos(0.4f);
  light.spot_blend = 0.15f;
  SceneMaterial m;
  m.specular_rgb = Eigen::Vector3f(1.0f, 1.0f, 1.0f);
  m.exponent = 100.0f;
  GlobalAppearance a(Method::kGlobal, {light}, {m}, false);
  a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 1, {});
  EXPECT_EQ(a.PayloadBytes(), 2 + 2 + 33 + 8 + 29 + 7);
  ByteWriter w;
  a.Serialize(w);
  EXPECT_EQ(w.bytes().size(), a.PayloadBytes());
  const auto back = ReadPayload(w.bytes());
  ASSERT_TRUE(back.ok()) << back.message();
  const SceneLight& b = static_cast<const GlobalAppearance&>(*back.value()).lights()[0];
  EXPECT_EQ(b.type, LightType::kSpot);
  EXPECT_EQ(b.spot_cos_half_angle, light.spot_cos_half_angle);
  EXPECT_EQ(b.spot_blend, 0.15f);
  const size_t cone = 4 + 1 + 8 * sizeof(float);  // the header, then the light's 33 bytes
  for (float bad : {-0.1f, 1.0f}) {
    std::string wide = w.bytes();
    std::memcpy(&wide[cone], &bad, sizeof(float));
    EXPECT_FALSE(ReadPayload(wide).ok()) << bad;
  }
  std::string blended = w.bytes();
  const float past_one = 1.5f;
  std::memcpy(&blended[cone + sizeof(float)], &past_one, sizeof(float));
  EXPECT_FALSE(ReadPayload(blended).ok());
  EXPECT_FALSE(ReadPayload(w.bytes().substr(0, cone + 4)).ok());  // truncated in the cone
  // Beneath the spot, 0.2 rad off its axis (inside the rim) and 0.5 rad (outside the cone).
  EXPECT_DOUBLE_EQ(light.HighlightWeightAt(Eigen::Vector3f(0.0f, 0.0f, 0.0f), 0.0, 100.0), 1.0);
  const Eigen::Vector3f inside(4.0f * std::tan(0.2f), 0.0f, 0.0f);
  EXPECT_NEAR(light.HighlightWeightAt(inside, 0.0, 100.0), std::cos(0.2), 1e-6);
  EXPECT_EQ(light.HighlightWeightAt(Eigen::Vector3f(4.0f * std::tan(0.5f), 0.0f, 0.0f), 0.0, 100.0),
            0.0);
  EXPECT_EQ(light.EmittedTowards(Eigen::Vector3f(0.0f, 0.0f, 5.0f)), 0.0f);  // behind it
}

// What a light's penumbrae measured travels with it through the model file (flag 16, 24 bytes a
// light), leaves its shading alone, and a model whose shadows measured nothing is byte for byte
// what it was before the record existed. A rectangle on a point light, a short side longer than
// the long one, an axis that is not unit, or a measured directional light is refused.
TEST(GlobalAppearance, ALightsPenumbraRoundTripsAndABadOneIsRefused) {
  SceneLight area;
  area.type = LightType::kArea;
  area.position_m = Eigen::Vector3f(-2.0f, -2.5f, 2.8f);
  area.direction = Eigen::Vector3f(0.5f, 0.6f, -0.6f).normalized();
  SceneLight point;
  point.position_m = Eigen::Vector3f(3.0f, 0.0f, 4.0f);
  SceneMaterial m;
  m.specular_rgb = Eigen::Vector3f(1.0f, 1.0f, 1.0f);
  m.exponent = 100.0f;
  const auto payload = [&](const SceneLight& first) {
    GlobalAppearance a(Method::kGlobal, {first, point}, {m}, false);
    a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 3, {});
    ByteWriter w;
    a.Serialize(w);
    EXPECT_EQ(w.bytes().size(), a.PayloadBytes());
    return w.bytes();
  };
  const std::string unmeasured = payload(area);
  EXPECT_EQ(unmeasured[0], 2);  // leaf data only
  SceneLight measured = area;
  measured.penumbra.radius_m = 0.52f;
  measured.penumbra.long_m = 1.3f;
  measured.penumbra.short_m = 0.62f;
  measured.penumbra.long_axis = area.direction.unitOrthogonal();
  const std::string bytes = payload(measured);
  EXPECT_EQ(bytes[0], 2 | 16);
  ASSERT_EQ(bytes.size(), unmeasured.size() + 2 * GlobalAppearance::kBytesPerPenumbra);
  const auto back = ReadPayload(bytes);
  ASSERT_TRUE(back.ok()) << back.message();
  const auto& g = static_cast<const GlobalAppearance&>(*back.value());
  EXPECT_EQ(g.lights()[0].penumbra.radius_m, 0.52f);
  EXPECT_EQ(g.lights()[0].penumbra.long_m, 1.3f);
  EXPECT_EQ(g.lights()[0].penumbra.short_m, 0.62f);
  EXPECT_EQ(g.lights()[0].penumbra.long_axis, measured.penumbra.long_axis);
  EXPECT_FALSE(g.lights()[1].penumbra.measured());
  EXPECT_EQ(g.lights()[0].radius_m, 0.0f);  // the highlights' size is the light's own
  const Eigen::Vector3d to_camera = Eigen::Vector3d(-0.6, 0.0, 0.8);
  const auto unsized = ReadPayload(unmeasured);
  ASSERT_TRUE(unsized.ok());
  EXPECT_EQ(g.Radiance(0, Eigen::Vector3f::Zero(), to_camera),
            unsized.value()->Radiance(0, Eigen::Vector3f::Zero(), to_camera));
  // The record follows the two lights' tables (33 bytes each) and the material's 29.
  const size_t record = 4 + 2 * 33 + 29;
  const auto refused = [&](size_t at, float value) {
    std::string bad = bytes;
    std::memcpy(&bad[record + at], &value, sizeof(float));
    return !ReadPayload(bad).ok();
  };
  EXPECT_TRUE(refused(2 * sizeof(float), 1.5f));  // the short side past the long one
  EXPECT_TRUE(refused(3 * sizeof(float), 0.9f));  // the axis no longer unit
  EXPECT_TRUE(refused(0, std::nanf("")));
  EXPECT_TRUE(refused(0, 0.0f));  // sides without a radius
  EXPECT_TRUE(refused(GlobalAppearance::kBytesPerPenumbra + sizeof(float), 1.0f));  // point's
  EXPECT_FALSE(refused(GlobalAppearance::kBytesPerPenumbra, 0.1f));  // a point's disc is fine
  EXPECT_FALSE(ReadPayload(bytes.substr(0, record + 10)).ok());
  SceneLight sun;
  sun.type = LightType::kDirectional;
  sun.penumbra.radius_m = 0.1f;
  EXPECT_FALSE(ReadPayload(payload(sun)).ok());
}

// Phong's cos^n has the zonal coefficients 2 pi / (n + 1), 2 pi / (n + 2) and
// pi (3 / (n + 3) - 1 / (n + 1)) (the Funk-Hecke integrals of t^n against P_0, P_1, P_2): the
// numerical ones match to a part in 1e6 from a broad lobe to n = 1e6, a near-mirror's (measured:
// 5e-12 at n = 1e4, 5e-10 at 1e6, growing with n from the rounding of the integrand).
// The half-vector shapes have their own; each lobe blurs band 2 more than band 1, and the
// sharper the lobe the less.
TEST(LobeZonalCoefficients, PhongsMatchTheClosedFormAndEveryShapeBlursLessAsItSharpens) {
  for (const double n : {1.0, 7.5, 200.0, 1e4, 1e6}) {
    const std::array<double, 3> got = LobeZonalCoefficients(LobeShape::kPhong, n);
    const double want[3] = {2.0 * M_PI / (n + 1.0), 2.0 * M_PI / (n + 2.0),
                            M_PI * (3.0 / (n + 3.0) - 1.0 / (n + 1.0))};
    for (int l = 0; l < 3; ++l) EXPECT_NEAR(got[l] / want[l], 1.0, 1e-6) << n << " band " << l;
  }
  for (const LobeShape shape :
       {LobeShape::kPhong, LobeShape::kBlinnPhong, LobeShape::kGgx, LobeShape::kMicrofacet}) {
    double previous_ratio = 0.0;
    for (const double n : {4.0, 40.0, 400.0, 4000.0}) {
      const std::array<double, 3> c = LobeZonalCoefficients(shape, n);
      EXPECT_GT(c[0], 0.0);
      EXPECT_LT(c[0], 2.0 * M_PI);  // at most the hemisphere
      EXPECT_LT(c[2], c[1]);
      EXPECT_LT(c[1], c[0]);
      EXPECT_GT(c[2] / c[0], previous_ratio) << LobeShapeName(shape) << " " << n;
      previous_ratio = c[2] / c[0];
    }
    // Nearly a mirror at n = 4000: measured 0.9993 (Phong), 0.997 (Blinn-Phong), 0.984 (GGX,
    // whose long tail blurs most).
    EXPECT_GT(previous_ratio, 0.98) << LobeShapeName(shape);
  }
}

// The microfacet lobe (Cook-Torrance with GGX): 1 at its peak seen along the normal, reciprocal
// as a BRDF (its falloff over n.l, the BRDF times 4, is the same with light and viewer swapped),
// and, for a rough lobe lit at grazing, brightest past the mirror direction, towards grazing
// (the off-specular peak), where a sharp one peaks at the mirror direction. Finite and >= 0 at
// a viewer 1e-6 from the horizon, exponents up to 1e4 and with a sized light.
TEST(MicrofacetLobe, UnitPeakReciprocalAndItsRoughPeakLeavesTheMirror) {
  const auto falloff = [](const Eigen::Vector3d& l, const Eigen::Vector3d& v, double n,
                          double beta = 0.0) {
    const Eigen::Vector3d nz = Eigen::Vector3d::UnitZ();
    return SpecularFalloff(LobeShape::kMicrofacet, nz.data(), l.data(), v.data(), n, beta);
  };
  const auto at = [](double polar_rad, double azimuth_rad) {
    return Eigen::Vector3d(std::sin(polar_rad) * std::cos(azimuth_rad),
                           std::sin(polar_rad) * std::sin(azimuth_rad), std::cos(polar_rad));
  };
  for (double n : {2.0, 40.0, 1e4})
    EXPECT_NEAR(falloff(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(), n), 1.0, 1e-12) << n;
  for (const auto& [l, v] :
       {std::pair(at(0.3, 0.0), at(1.2, 2.5)), std::pair(at(1.5, 1.0), at(0.7, 3.0))}) {
    EXPECT_NEAR(falloff(l, v, 60.0) / l.z(), falloff(v, l, 60.0) / v.z(),
                1e-12 * falloff(l, v, 60.0) / l.z());
  }
  // Light 75 degrees off the normal; the viewer swept through the plane of incidence.
  const Eigen::Vector3d light = at(75.0 * M_PI / 180.0, 0.0);
  const auto peak_deg = [&](double n) {
    double best = 0.0, best_deg = 0.0;
    for (double deg = 0.0; deg < 90.0; deg += 0.05) {
      const double f = falloff(light, at(deg * M_PI / 180.0, M_PI), n);
      if (f > best) best = f, best_deg = deg;
    }
    return best_deg;
  };
  // A Principled roughness of about 0.55: measured, at the horizon; n = 1e4: 75.05 degrees.
  EXPECT_GT(peak_deg(20.0), 80.0);
  EXPECT_NEAR(peak_deg(1e4), 75.0, 0.5);
  for (double n : {2.0, 100.0, 1e4}) {
    for (double beta : {0.0, 0.05}) {
      const double f = falloff(light, at(M_PI / 2.0 - 1e-6, M_PI), n, beta);
      EXPECT_TRUE(std::isfinite(f) && f >= 0.0) << n << " " << beta << " " << f;
    }
  }
  // A sized light (0.05 rad) flattens the top: 2 degrees off the mirror direction of a light 45
  // degrees off the normal, a point light's n = 1e4 lobe has fallen to a sixth (measured), the
  // sized one's only by what G, F and 1 / n.v change over 2 degrees (measured 4.6%).
  const Eigen::Vector3d lit = at(M_PI / 4.0, 0.0), mirror = at(M_PI / 4.0, M_PI),
                        off = at(47.0 * M_PI / 180.0, M_PI);
  EXPECT_GT(falloff(lit, mirror, 1e4) / falloff(lit, off, 1e4), 5.0);
  EXPECT_NEAR(falloff(lit, mirror, 1e4, 0.05) / falloff(lit, off, 1e4, 0.05), 1.0, 0.08);
}

// A sphere light of radius 0.5 m at 5 m subtends beta = asin(0.1) = 5.74 deg. A sharp lobe
// (n = 1e4) is flat at its peak up to nearly beta from the mirror direction, then cos^n(theta - b).
TEST(DiscFalloff, FlatOverTheDiscThenThePhongBellFromItsEdge) {
  const double beta = std::asin(0.1), n = 1e4;
  const double b = FlatTopRad(beta, n);
  EXPECT_NEAR(b, beta, 0.01 * beta);  // 1/n = 1e-4 against beta^2 = 0.01
  for (double theta : {0.0, 0.5 * b, b - 1e-9}) {
    EXPECT_DOUBLE_EQ(DiscFalloff(std::cos(theta), n, beta), 1.0) << theta;
  }
  for (double theta : {b + 0.001, b + 0.01, 1.0, 2.0}) {
    // n = 1e4 turns rounding in the cosine into ~1e-12 (n x 1e-16).
    EXPECT_NEAR(DiscFalloff(std::cos(theta), n, beta), PhongFalloff(std::cos(theta - b), n), 1e-10)
        << theta;
  }
  // Continuous at the edge, the point light at beta = 0, and finite at the poles of c.
  EXPECT_NEAR(DiscFalloff(std::cos(b + 1e-9), n, beta), 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(DiscFalloff(0.9, n, 0.0), PhongFalloff(0.9, n));
  for (double c : {-1.0, -1.0 - 1e-15, 1.0, 1.0 + 1e-15}) {
    const double f = DiscFalloff(c, 1e4, beta);
    EXPECT_TRUE(std::isfinite(f) && f >= 0.0 && f <= 1.0) << c;
  }
}

TEST(DiscFalloff, ABroadLobeStaysABell) {
  // n = 10 (variance 0.1) against a disc of 0.05 rad (0.0025): the flat top is 1.2 mrad, and the
  // lobe within 0.3% of the point light's everywhere.
  const double beta = 0.05, n = 10.0;
  EXPECT_LT(FlatTopRad(beta, n), 0.03 * beta);
  for (double theta : {0.0, 0.1, 0.5, 1.0}) {
    EXPECT_NEAR(DiscFalloff(std::cos(theta), n, beta), PhongFalloff(std::cos(theta), n), 3e-3)
        << theta;
  }
}

TEST_F(GlobalAppearanceTest, ASizedLightGivesAFlatToppedHighlight) {
  SceneLight light;
  light.position_m = Eigen::Vector3f(3.0f, 0.0f, 4.0f);
  light.radius_m = 0.5f;  // at 5 m: beta = 5.74 deg
  SceneMaterial m;
  m.specular_rgb = Eigen::Vector3f(0.5f, 0.25f, 1.0f);
  m.exponent = 5000.0f;  // flat top 5.68 deg
  GlobalAppearance a(Method::kGlobal, {light}, {m}, false);
  a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 1, {});
  a.AttachPositions(position_, 0.1);
  const double base = std::atan2(0.8, -0.6);
  auto at = [&](double off_deg) {
    const double t = base + off_deg * M_PI / 180;
    return a.Radiance(0, bg_, Eigen::Vector3d(std::cos(t), 0.0, std::sin(t))).z() - bg_.z();
  };
  const double b_deg = FlatTopRad(std::asin(0.1), 5000.0) * 180 / M_PI;
  EXPECT_NEAR(at(5.0), 1.0f, 1e-5);  // inside the disc: the full colour
  // A point light's lobe is 1e-8 there: cos(5 deg)^5000.
  EXPECT_NEAR(at(b_deg + 1.0), std::pow(std::cos(1.0 * M_PI / 180), 5000.0), 1e-4);  // 0.47
  // As a bell (EffectiveLobes), the one of the same half-width: flat top + acos(0.5^(1/n)).
  const float n_eq = a.EffectiveLobes(0)[0].exponent;
  const double half_deg = b_deg + std::acos(std::pow(0.5, 1.0 / 5000.0)) * 180 / M_PI;
  EXPECT_NEAR(std::pow(std::cos(half_deg * M_PI / 180), n_eq), 0.5, 0.02);
  // The PLY carries the true exponent and the flat top, for the Blender material.
  const std::vector<std::string> names = a.PlyFloatNames();
  std::vector<float> row(names.size());
  a.PlyFloats(0, row.data());
  auto column = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name;
    return it == names.end() ? -1.0f : row[it - names.begin()];
  };
  EXPECT_EQ(column("lobe0_exponent"), 5000.0f);
  EXPECT_NEAR(column("lobe0_flat_top"), b_deg * M_PI / 180, 1e-6);
  EXPECT_EQ(column("lobe1_flat_top"), 0.0f);  // an absent lobe
}

// Eight lights around one leaf, each seen: the PLY has a slot per lobe, not the two slots a model
// with fewer lobes gets, and every slot holds its light's mirror direction.
TEST(GlobalAppearancePly, HasASlotForEveryLobeOfTheFullestLeaf) {
  std::vector<SceneLight> lights(GlobalAppearance::kMaxLights);
  for (size_t k = 0; k < lights.size(); ++k) {
    const double az = 2.0 * M_PI * k / lights.size();
    lights[k].position_m = Eigen::Vector3f(3.0f * std::cos(az), 3.0f * std::sin(az), 4.0f);
  }
  SceneMaterial m;
  m.specular_rgb = Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  m.exponent = 50.0f;
  GlobalAppearance a(Method::kGlobal, lights, {m}, false);
  a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 0xFF, {});  // sees all eight
  a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 0x01, {});  // sees one
  const std::vector<Eigen::Vector3f> position(2, Eigen::Vector3f::Zero());
  a.AttachPositions(position, 0.1);
  const std::vector<std::string> names = a.PlyFloatNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "lobe7_exponent"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), "lobe8_exponent"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "lobe7_flat_top"), names.end());
  std::vector<float> row(names.size());
  a.PlyFloats(0, row.data());
  EXPECT_EQ(row[0], 8.0f);  // lobe_count
  for (size_t k = 0; k < lights.size(); ++k) {
    const Eigen::Vector3f l = lights[k].position_m.normalized();
    const Eigen::Vector3f mirror(-l.x(), -l.y(), l.z());
    const Eigen::Vector3f dir(row[1 + 7 * k], row[2 + 7 * k], row[3 + 7 * k]);
    EXPECT_TRUE(dir.isApprox(mirror, 1e-5f)) << k;
  }
  a.PlyFloats(1, row.data());
  EXPECT_EQ(row[0], 1.0f);
  EXPECT_EQ(row[1 + 7 * 7 + 3], 0.0f);  // an absent lobe has no colour
}

TEST(OctahedralNormals, RoundTripWithinATenthOfAMilliradian) {
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double z = -1.0 + 2.0 * (i + 0.5) / 2000, phi = 2.399963 * i;
    const Eigen::Vector3f v(std::sqrt(1 - z * z) * std::cos(phi),
                            std::sqrt(1 - z * z) * std::sin(phi), z);
    const Eigen::Vector3f back = DecodeOctahedral(EncodeOctahedral(v));
    worst = std::max(worst, static_cast<double>((back - v.normalized()).norm()));  // ~ the angle
  }
  // Measured: 6.0e-5 rad (0.0034 deg) at worst over 2000 directions, poles included.
  EXPECT_LT(worst, 1e-4);
  const std::vector<Eigen::Vector3f> special = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}};
  for (const Eigen::Vector3f& v : special) {
    EXPECT_LT((DecodeOctahedral(EncodeOctahedral(v)) - v).norm(), 1e-6f);  // poles and seams
  }
}

}  // namespace
}  // namespace lumitree
