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
