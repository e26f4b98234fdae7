#include "appearance/global_appearance.h"

#include <gtest/gtest.h>

namespace lumitree {
namespace {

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
    a.AttachPositions(position_);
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

TEST_F(GlobalAppearanceTest, ShadowedOrBackFacingGivesTheBackground) {
  const GlobalAppearance shadowed = Make(LobeShape::kPhong, 0);
  EXPECT_EQ(shadowed.Radiance(0, bg_, Eigen::Vector3d(-0.6, 0.0, 0.8)), bg_);
  EXPECT_TRUE(shadowed.EffectiveLobes(0).empty());
  const GlobalAppearance lit = Make(LobeShape::kPhong, 1);
  EXPECT_EQ(lit.Radiance(0, bg_, Eigen::Vector3d(0.0, 0.0, -1.0)), bg_);  // viewer below
}

// A sphere light of radius 0.5 m at 5 m subtends beta = asin(0.1) = 5.74 deg: the lobe is flat at
// its peak up to beta from the mirror direction, then cos^n(theta - beta).
TEST(DiscFalloff, FlatOverTheDiscThenThePhongBellFromItsEdge) {
  const double beta = std::asin(0.1), n = 200.0;
  for (double theta_deg : {0.0, 2.0, 5.7}) {
    EXPECT_DOUBLE_EQ(DiscFalloff(std::cos(theta_deg * M_PI / 180), n, beta), 1.0) << theta_deg;
  }
  for (double theta : {beta + 0.01, beta + 0.1, 1.0, 2.0}) {
    EXPECT_NEAR(DiscFalloff(std::cos(theta), n, beta), PhongFalloff(std::cos(theta - beta), n), 1e-12) << theta;
  }
  // Continuous at the edge, the point light at beta = 0, and finite at the poles of c.
  EXPECT_NEAR(DiscFalloff(std::cos(beta + 1e-9), n, beta), 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(DiscFalloff(0.9, n, 0.0), PhongFalloff(0.9, n));
  for (double c : {-1.0, -1.0 - 1e-15, 1.0, 1.0 + 1e-15}) {
    const double f = DiscFalloff(c, 1e4, beta);
    EXPECT_TRUE(std::isfinite(f) && f >= 0.0 && f <= 1.0) << c;
  }
}

TEST_F(GlobalAppearanceTest, ASizedLightGivesAFlatToppedHighlight) {
  GlobalAppearance point = Make(LobeShape::kPhong, 1);
  SceneLight light;
  light.position_m = Eigen::Vector3f(3.0f, 0.0f, 4.0f);
  light.radius_m = 0.5f;  // at 5 m: beta = 5.74 deg
  SceneMaterial m;
  m.specular_rgb = Eigen::Vector3f(0.5f, 0.25f, 1.0f);
  m.exponent = 200.0f;
  GlobalAppearance a(Method::kGlobal, {light}, {m}, false);
  a.AddLeaf(Eigen::Vector3f::UnitZ(), 0, 1, {});
  a.AttachPositions(position_);
  const double base = std::atan2(0.8, -0.6);
  auto at = [&](const GlobalAppearance& g, double off_deg) {
    const double t = base + off_deg * M_PI / 180;
    return g.Radiance(0, bg_, Eigen::Vector3d(std::cos(t), 0.0, std::sin(t))).z() - bg_.z();
  };
  EXPECT_NEAR(at(a, 5.0), 1.0f, 1e-5);  // inside the disc: the full colour
  EXPECT_NEAR(at(point, 5.0), std::pow(std::cos(5.0 * M_PI / 180), 200.0), 1e-4);  // 0.47
  EXPECT_NEAR(at(a, 15.74), std::pow(std::cos(10.0 * M_PI / 180), 200.0), 1e-3);
  // For display, the bell of the same half-width: beta + acos(0.5^(1/200)) = 10.5 deg.
  const float n_eq = a.EffectiveLobes(0)[0].exponent;
  EXPECT_NEAR(std::pow(std::cos(10.5 * M_PI / 180), n_eq), 0.5, 0.02);
}

TEST(OctahedralNormals, RoundTripWithinATenthOfAMilliradian) {
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double z = -1.0 + 2.0 * (i + 0.5) / 2000, phi = 2.399963 * i;
    const Eigen::Vector3f v(std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi), z);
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
