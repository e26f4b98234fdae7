#include "scene/shading_light_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace lumitree {
namespace {

constexpr double kSphereRadiusM = 0.5;
const Eigen::Vector3d kSphereCentreM(0.0, 0.0, 0.5);

// A matte scene of leaves: a floor 4 m across (material 0) and a sphere standing on it
// (material 1), each leaf with its normal. `albedo(material, position)` gives each leaf its
// diffuse colour.
struct MatteScene {
  std::vector<Eigen::Vector3f> position, normal, background;
  std::vector<uint16_t> material;

  template <typename Albedo>
  MatteScene(const std::vector<SceneLight>& lights, const Eigen::Vector3d& power, Albedo albedo) {
    for (int i = 0; i < 60; ++i) {
      for (int j = 0; j < 60; ++j) Add({-2.0 + i / 15.0, -2.0 + j / 15.0, 0.0}, {0, 0, 1}, 0);
    }
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < 1500; ++i) {
      const double z = 1.0 - (2.0 * i + 1.0) / 1500.0, r = std::sqrt(1.0 - z * z);
      const Eigen::Vector3d n(r * std::cos(golden * i), r * std::sin(golden * i), z);
      if (n.z() > -0.9) Add(kSphereCentreM + kSphereRadiusM * n, n, 1);  // not inside the floor
    }
    const std::vector<uint8_t> seen = Visibility(lights);
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.003);  // about Cycles' at 16 spp, per leaf
    for (size_t k = 0; k < position.size(); ++k) {
      Eigen::Vector3d rgb = Eigen::Vector3d::Constant(0.02);  // light from elsewhere
      for (size_t l = 0; l < lights.size(); ++l) {
        if (!((seen[k] >> l) & 1u)) continue;
        const SceneLight& light = lights[l];
        const Eigen::Vector3d p = position[k].cast<double>(), n = normal[k].cast<double>();
        if (light.type == LightType::kDirectional) {
          rgb += power * std::max(0.0, n.dot(light.direction.cast<double>()));
        } else {
          const Eigen::Vector3d d = light.position_m.cast<double>() - p;
          rgb += power * std::max(0.0, n.dot(d)) / std::pow(d.norm(), 3) *
                 light.SpotShareTowards(position[k]);
        }
      }
      const Eigen::Vector3d colour = albedo(material[k], position[k].cast<double>());
      const Eigen::Vector3d noisy =
          rgb.cwiseProduct(colour) + Eigen::Vector3d::NullaryExpr([&] { return noise(rng); });
      background.push_back(noisy.cwiseMax(0.0).cast<float>());
    }
  }

  void Add(const Eigen::Vector3d& p, const Eigen::Vector3d& n, uint16_t m) {
    position.push_back(p.cast<float>());
    normal.push_back(n.cast<float>());
    material.push_back(m);
  }

  // The sphere's shadow, exactly: a leaf sees a light in front of it unless the ray to it
  // passes through the sphere.
  std::vector<uint8_t> Visibility(std::span<const SceneLight> lights) const {
    std::vector<uint8_t> bits(position.size(), 0);
    for (size_t k = 0; k < position.size(); ++k) {
      const Eigen::Vector3d p = position[k].cast<double>(), n = normal[k].cast<double>();
      for (size_t l = 0; l < lights.size(); ++l) {
        const Eigen::Vector3d dir = lights[l].DirectionFrom(position[k]).cast<double>();
        if (n.dot(dir) <= 0.0) continue;
        const Eigen::Vector3d o = p + 1e-6 * n - kSphereCentreM;
        const double b = o.dot(dir), c = o.squaredNorm() - kSphereRadiusM * kSphereRadiusM;
        const bool hits = b * b - c > 0.0 && -b - std::sqrt(b * b - c) > 0.0;
        if (!hits) bits[k] |= static_cast<uint8_t>(1u << l);
      }
    }
    return bits;
  }

  ShadingSearchResult Search(const ShadingSearchOptions& o = {}) const {
    const ShadingFitOptions fit;
    const std::vector<size_t> leaves = ShadingLeaves(material, 2, fit);
    const ShadingFitInput in{position, normal, background, material, {}, {}};
    return FindLightsInShading(
        in, leaves, [this](std::span<const SceneLight> l) { return Visibility(l); }, fit, o);
  }
};

Eigen::Vector3d FlatAlbedo(uint16_t material, const Eigen::Vector3d&) {
  return material == 0 ? Eigen::Vector3d(0.5, 0.5, 0.5) : Eigen::Vector3d(0.7, 0.2, 0.15);
}

SceneLight PointLight(const Eigen::Vector3d& p) {
  SceneLight l;
  l.position_m = p.cast<float>();
  return l;
}

// One point light over a floor and a sphere, its shadow traced: the search puts it back, and
// a second light explains nothing more.
TEST(ShadingLightSearch, FindsAPointLightFromAFloorAndASphere) {
  const Eigen::Vector3d truth_m(1.5, -2.0, 3.0);
  const MatteScene scene({PointLight(truth_m)}, Eigen::Vector3d::Constant(8.0), FlatAlbedo);
  const ShadingSearchResult r = scene.Search();
  ASSERT_EQ(r.lights.size(), 1u);
  ASSERT_EQ(r.lights[0].type, LightType::kPoint);
  const double error_m = (r.lights[0].position_m.cast<double>() - truth_m).norm();
  std::printf("point light %.4f m off (%.3f%%), gains", error_m, 100 * error_m / truth_m.norm());
  for (const auto& st : r.steps) std::printf(" %.4f", st.Gain());
  std::printf("\n");
  // Measured with the leaves' noise: 0.04% of its distance off; the light gains 99.7% of the
  // held-out cost, a second one -0.3%.
  EXPECT_LT(error_m, 0.005 * truth_m.norm());
  // One at a time, then the one light against none in the joint search.
  ASSERT_EQ(r.steps.size(), 3u);
  EXPECT_FALSE(r.steps[1].kept);
  EXPECT_TRUE(r.steps[2].kept);
}

// Two point lights on either side of the sphere, as `two_lights` has them, over a matte scene.
// One light at a time, the first is their compromise, placed for no other light; the next two
// each go near one of the lights, and the compromise is never dropped. Placed together and
// pruned, the two are found.
TEST(ShadingLightSearch, FindsTwoLightsTogetherWhereNeitherEarnsItsPlaceAlone) {
  const Eigen::Vector3d a_m(1.8, 1.2, 2.1), b_m(-0.3, -2.2, 2.1);
  const MatteScene scene({PointLight(a_m), PointLight(b_m)}, Eigen::Vector3d::Constant(4.0),
                         FlatAlbedo);
  ShadingSearchOptions greedy;
  greedy.joint_search = false;
  const ShadingSearchResult alone = scene.Search(greedy);
  const ShadingSearchResult r = scene.Search();
  std::printf("one at a time: %zu light(s), gains", alone.lights.size());
  for (const auto& st : alone.steps) std::printf(" %.4f", st.Gain());
  std::printf("; together: %zu light(s), gains", r.lights.size());
  for (const auto& st : r.steps) std::printf(" %.4f", st.Gain());
  std::printf("\n");
  // Measured: one at a time keeps 3 lights (gains 37%, 34%, 50%); together 2, each gaining
  // 99.7% against the other alone.
  EXPECT_NE(alone.lights.size(), 2u);
  ASSERT_EQ(r.lights.size(), 2u);
  for (const Eigen::Vector3d& truth : {a_m, b_m}) {
    double error_m = std::numeric_limits<double>::infinity();
    for (const SceneLight& l : r.lights)
      error_m = std::min(error_m, (l.position_m.cast<double>() - truth).norm());
    std::printf("light %.4f m off (%.3f%%)\n", error_m, 100 * error_m / truth.norm());
    // Measured: 0.02% and 0.06% of their distances.
    EXPECT_LT(error_m, 0.005 * truth.norm());
  }
}

// A spot aimed between the sphere and the floor's centre, and a point light on the other side,
// as a room lit by a spot and a fill. As a point light, the spot explains its lit ellipse only
// with a second, low light under it, and neither earns its place; tried as a spot, it does.
TEST(ShadingLightSearch, FindsASpotAndAPointLightTogether) {
  SceneLight spot = PointLight({-1.2, -1.0, 2.4});
  spot.type = LightType::kSpot;
  spot.direction = (Eigen::Vector3f(0.2f, 0.1f, 0.0f) - spot.position_m).normalized();
  spot.spot_cos_half_angle = std::cos(25.0f * std::numbers::pi_v<float> / 180.0f);
  spot.spot_blend = 0.15f;
  const SceneLight fill = PointLight({1.5, 1.2, 2.1});
  const MatteScene scene({spot, fill}, Eigen::Vector3d::Constant(3.0), FlatAlbedo);
  ShadingSearchOptions greedy;
  greedy.joint_search = false;
  const ShadingSearchResult alone = scene.Search(greedy);
  const ShadingSearchResult r = scene.Search();
  std::printf("one at a time: %zu light(s); together: %zu light(s), gains", alone.lights.size(),
              r.lights.size());
  for (const auto& st : r.steps) std::printf(" %.4f", st.Gain());
  std::printf("\n");
  ASSERT_EQ(r.lights.size(), 2u);
  const int s = r.lights[0].type == LightType::kSpot ? 0 : 1;
  ASSERT_EQ(r.lights[s].type, LightType::kSpot);
  EXPECT_EQ(r.lights[1 - s].type, LightType::kPoint);
  const double spot_error =
                   (r.lights[s].position_m - spot.position_m).norm() / spot.position_m.norm(),
               fill_error =
                   (r.lights[1 - s].position_m - fill.position_m).norm() / fill.position_m.norm();
  const double axis_deg = std::acos(std::min(1.0f, r.lights[s].direction.dot(spot.direction))) *
                          180.0 / std::numbers::pi;
  std::printf("spot %.3f%% off, axis %.2f deg, fill %.3f%% off\n", 100 * spot_error, axis_deg,
              100 * fill_error);
  // Measured: one at a time none (the first light gains 17%); together the spot 0.47% off, its
  // axis 0.02 degrees, the fill 0.05%, each gaining 99% against the other alone. Without the
  // spot try: two point lights.
  EXPECT_LT(spot_error, 0.02);
  EXPECT_LT(fill_error, 0.02);
  EXPECT_LT(axis_deg, 2.0);
}

// A sun low over the floor (10 degrees up): on the floor it is a constant, so only the sphere
// says where it is.
TEST(ShadingLightSearch, FindsALowSunFromTheSphere) {
  SceneLight sun;
  sun.type = LightType::kDirectional;
  const double elevation = 10.0 * std::numbers::pi / 180.0;
  sun.direction =
      Eigen::Vector3f(-std::cos(elevation) * 0.6, std::cos(elevation) * 0.8, std::sin(elevation));
  const MatteScene scene({sun}, Eigen::Vector3d::Constant(1.2), FlatAlbedo);
  const ShadingSearchResult r = scene.Search();
  ASSERT_EQ(r.lights.size(), 1u);
  const Eigen::Vector3f found = r.lights[0].DirectionFrom(kSphereCentreM.cast<float>());
  const double angle_deg =
      std::acos(std::min(1.0f, found.dot(sun.direction))) * 180.0 / std::numbers::pi;
  std::printf("sun %.3f deg off, type %d, gains", angle_deg, int(r.lights[0].type));
  for (const auto& st : r.steps) std::printf(" %.4f", st.Gain());
  std::printf("\n");
  // Measured: 0.08 degrees off, and directional: no point light along it costs less.
  EXPECT_LT(angle_deg, 0.5);
  EXPECT_EQ(r.lights[0].type, LightType::kDirectional);
}

// Even light over a checkered floor and a checkered sphere: the colours are a texture, which
// no light explains, so none is kept.
TEST(ShadingLightSearch, KeepsNoLightForATexture) {
  SceneLight above;
  above.type = LightType::kDirectional;
  above.direction = Eigen::Vector3f::UnitZ();
  const auto checker = [](uint16_t, const Eigen::Vector3d& p) {
    const int parity = (int(std::floor(3.0 * p.x())) + int(std::floor(3.0 * p.y())) +
                        int(std::floor(3.0 * p.z()))) &
                       1;
    return Eigen::Vector3d::Constant(parity ? 0.8 : 0.2);
  };
  // The sphere lit from above would show its shading; lit from everywhere it shows none.
  const MatteScene scene({}, Eigen::Vector3d::Zero(), checker);
  const ShadingSearchResult r = scene.Search();
  std::printf("texture gains");
  for (const auto& st : r.steps) std::printf(" %.4f", st.Gain());
  std::printf("\n");
  // Measured: the best candidate lowers the searched leaves' cost too little to be placed, and
  // lowers the held-out leaves' by 0.3% (placed, it cost them 19 times more).
  EXPECT_TRUE(r.lights.empty());
  ASSERT_EQ(r.steps.size(), 1u);
}

// A plane under a directional light from straight above: the light's falloff is 1 on every
// leaf, the same column as the ambient term, so the fit is rank-deficient. It stays finite, no
// coefficient is negative, and the prediction still matches.
TEST(ShadingCoefficients, RankDeficientPlaneStaysFiniteAndNonNegative) {
  std::vector<Eigen::Vector3f> position, normal, background;
  std::vector<uint16_t> material;
  for (int i = 0; i < 100; ++i) {
    position.emplace_back(0.1f * (i % 10), 0.1f * (i / 10), 0.0f);
    normal.push_back(Eigen::Vector3f::UnitZ());
    background.emplace_back(0.3f, 0.2f, 0.1f);
    material.push_back(0);
  }
  SceneLight above;
  above.type = LightType::kDirectional;
  above.direction = Eigen::Vector3f::UnitZ();
  const std::vector<SceneLight> lights = {above};
  const std::vector<uint8_t> visible(position.size(), 1);
  const ShadingFitInput in{position, normal, background, material, visible, lights};
  std::vector<size_t> leaves(position.size());
  for (size_t i = 0; i < leaves.size(); ++i) leaves[i] = i;
  const ShadingSearchOptions o;
  const ShadingCoefficients c = FitShadingCoefficients(in, leaves, o);
  ASSERT_EQ(c.a.size(), 1u);
  for (const Eigen::Vector3d& a : c.a[0]) {
    EXPECT_TRUE(a.allFinite());
    EXPECT_GE(a.minCoeff(), 0.0);
  }
  EXPECT_NEAR((c.a[0][0] + c.a[0][1] - Eigen::Vector3d(0.3, 0.2, 0.1)).norm(), 0.0, 1e-6);
  EXPECT_LT(ShadingCostOf(in, c, leaves, o), 1e-10);
}

// Leaves darker where a light falls would need a negative power: the light's coefficient is
// held at 0 and the ambient term takes the (robust) level.
TEST(ShadingCoefficients, ANegativePowerIsHeldAtZero) {
  std::vector<Eigen::Vector3f> position, normal, background;
  std::vector<uint16_t> material;
  SceneLight sun;
  sun.type = LightType::kDirectional;
  sun.direction = Eigen::Vector3f(0.6f, 0.0f, 0.8f);
  for (int i = 0; i < 200; ++i) {
    const float a = 0.03f * i;  // normals turning through 6 radians about y
    normal.emplace_back(std::sin(a), 0.0f, std::cos(a));
    position.push_back(normal.back());
    const float lit = std::max(0.0f, normal.back().dot(sun.direction));
    background.push_back(Eigen::Vector3f::Constant(0.5f - 0.3f * lit));
    material.push_back(0);
  }
  const std::vector<SceneLight> lights = {sun};
  const std::vector<uint8_t> visible(position.size(), 1);
  const ShadingFitInput in{position, normal, background, material, visible, lights};
  std::vector<size_t> leaves(position.size());
  for (size_t i = 0; i < leaves.size(); ++i) leaves[i] = i;
  const ShadingCoefficients c = FitShadingCoefficients(in, leaves, ShadingSearchOptions{});
  EXPECT_EQ(c.a[0][1], Eigen::Vector3d::Zero());
  EXPECT_GT(c.a[0][0].minCoeff(), 0.2);
  EXPECT_LT(c.a[0][0].maxCoeff(), 0.5);
}

// Too few leaves to split into a fit and a judge: nothing is tried.
TEST(ShadingLightSearch, ASingleLeafTriesNothing) {
  const std::vector<Eigen::Vector3f> position = {{0, 0, 0}}, normal = {{0, 0, 1}},
                                     background = {{0.5f, 0.5f, 0.5f}};
  const std::vector<uint16_t> material = {0};
  const ShadingFitInput in{position, normal, background, material, {}, {}};
  const std::vector<size_t> leaves = {0};
  const ShadingSearchResult r = FindLightsInShading(
      in, leaves,
      [](std::span<const SceneLight> l) { return std::vector<uint8_t>(1, (1u << l.size()) - 1); },
      ShadingFitOptions{}, ShadingSearchOptions{});
  EXPECT_TRUE(r.lights.empty());
  EXPECT_TRUE(r.steps.empty());
}

}  // namespace
}  // namespace lumitree
