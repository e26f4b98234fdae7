#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "scene/material_join.h"
#include "scene/materials.h"
#include "scene/penumbra_size.h"
#include "scene/shading_light_search.h"
#include "scene/visibility.h"

namespace lumitree {
namespace {

// Leaves on a grid of cells: `cells` are integer coordinates of occupied leaves (voxel 0.1 m).
struct Grid {
  explicit Grid(const std::vector<Eigen::Vector3i>& cells) {
    std::vector<uint64_t> keys;
    for (const auto& c : cells) keys.push_back(MortonEncode(c.x(), c.y(), c.z()));
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    octree = Octree(OctreeGrid(Eigen::Vector3d::Zero(), 0.1, 8), keys);
    for (uint64_t k : octree.keys()) {
      position.push_back(
          ((MortonDecode(k).cast<double>().array() + 0.5) * 0.1).matrix().cast<float>());
    }
  }
  size_t Index(const Eigen::Vector3i& c) const {
    return *octree.FindKey(MortonEncode(c.x(), c.y(), c.z()));
  }
  Octree octree{OctreeGrid(Eigen::Vector3d::Zero(), 1.0, 0), {}};
  std::vector<Eigen::Vector3f> position;
};

std::vector<Eigen::Vector3i> Plane(int x0, int x1, int y0, int y1, int z) {
  std::vector<Eigen::Vector3i> out;
  for (int x = x0; x < x1; ++x) {
    for (int y = y0; y < y1; ++y) out.emplace_back(x, y, z);
  }
  return out;
}

// The penumbra tests' scene: a floor 8 m across (voxel 0.1 m) under a roof 2 m square and 1 m
// above it, every normal up, lit by one light; the floor's leaves, the light's visibility bits
// and the shadow rays as the estimate traces them.
struct RoofedFloor {
  explicit RoofedFloor(const SceneLight& light) : g(Cells()), lights{light} {
    normal.assign(g.position.size(), Eigen::Vector3f::UnitZ());
    visible = LightVisibility(g.octree, g.position, normal, lights, vo);
    material.assign(g.position.size(), 0);
    for (size_t i = 0; i < g.position.size(); ++i) {
      if (g.position[i].z() < 1.0f) floor.push_back(i);
    }
  }
  static std::vector<Eigen::Vector3i> Cells() {
    auto cells = Plane(0, 80, 0, 80, 5);
    for (auto c : Plane(30, 50, 30, 50, 15)) cells.push_back(c);
    return cells;
  }
  // The input with these backgrounds (a span: `background` must outlive it).
  ShadingFitInput Input(std::span<const Eigen::Vector3f> background) const {
    return {g.position, normal, background, material, visible, lights};
  }
  Grid g;
  std::vector<SceneLight> lights;
  std::vector<Eigen::Vector3f> normal;
  VisibilityOptions vo;
  std::vector<uint8_t> visible;
  ShadowRays rays{g.octree, g.position, vo.start_offset_cells, vo.step_cells};
  std::vector<uint16_t> material;
  std::vector<size_t> floor;
};

TEST(Materials, TwoTouchingColoursAreTwoAndShadingIsOne) {
  const Grid g(Plane(10, 50, 10, 30, 5));
  std::vector<Eigen::Vector3f> rgb(g.position.size());
  for (size_t i = 0; i < rgb.size(); ++i) {
    const float x = g.position[i].x();
    // Red on the left, grey on the right; brightness falls by 4x across each half (shading).
    const float shade = 1.0f - 0.75f * std::fmod(x - 1.0f, 2.0f) / 2.0f;
    rgb[i] =
        (x < 3.0f ? Eigen::Vector3f(0.8f, 0.1f, 0.1f) : Eigen::Vector3f(0.5f, 0.5f, 0.5f)) * shade;
  }
  const MaterialClusters m = ClusterMaterials(g.octree, rgb, {});
  ASSERT_EQ(m.mean_rgb.size(), 2u);
  EXPECT_EQ(m.leaf_material[g.Index({10, 10, 5})], m.leaf_material[g.Index({29, 29, 5})]);
  EXPECT_NE(m.leaf_material[g.Index({10, 10, 5})], m.leaf_material[g.Index({30, 10, 5})]);
}

TEST(Materials, DarkLeavesAndSmallClustersHaveNoMaterial) {
  auto cells = Plane(10, 20, 10, 20, 5);                       // 100 leaves, one colour
  for (auto c : Plane(40, 43, 40, 43, 5)) cells.push_back(c);  // 9 leaves: too few
  const Grid g(cells);
  std::vector<Eigen::Vector3f> rgb(g.position.size(), Eigen::Vector3f(0.2f, 0.3f, 0.4f));
  rgb[g.Index({15, 15, 5})] = Eigen::Vector3f::Zero();  // black: no chromaticity
  const MaterialClusters m = ClusterMaterials(g.octree, rgb, {});
  ASSERT_EQ(m.mean_rgb.size(), 1u);
  EXPECT_EQ(m.leaves[0], 99u);
  EXPECT_EQ(m.leaf_material[g.Index({15, 15, 5})], kNoMaterialIndex);
  EXPECT_EQ(m.leaf_material[g.Index({41, 41, 5})], kNoMaterialIndex);
}

SceneMaterial Glossy(float exponent, const Eigen::Vector3f& specular_rgb,
                     LobeShape shape = LobeShape::kMicrofacet) {
  SceneMaterial m;
  m.exponent = exponent;
  m.specular_rgb = specular_rgb;
  m.shape = shape;
  return m;
}

TEST(MaterialJoin, LobesAgreeWithinTheirRatiosAndShape) {
  const MaterialJoinOptions o;
  const SceneMaterial a = Glossy(240.0f, Eigen::Vector3f::Constant(0.7f));
  EXPECT_TRUE(LobesAgree(a, Glossy(290.0f, Eigen::Vector3f::Constant(0.75f)), o));
  EXPECT_FALSE(LobesAgree(a, Glossy(470.0f, Eigen::Vector3f::Constant(0.7f)), o));    // 1.96x
  EXPECT_FALSE(LobesAgree(a, Glossy(240.0f, Eigen::Vector3f::Constant(1.6f)), o));    // 2.3x
  EXPECT_FALSE(LobesAgree(a, Glossy(240.0f, Eigen::Vector3f(0.9f, 0.6f, 0.6f)), o));  // tinted
  EXPECT_FALSE(
      LobesAgree(a, Glossy(240.0f, Eigen::Vector3f::Constant(0.7f), LobeShape::kPhong), o));
  EXPECT_FALSE(LobesAgree(a, SceneMaterial{}, o));  // a diffuse material
}

TEST(MaterialJoin, OnlyTouchingMaterialsWithAgreeingLobesAreOneGroup) {
  // Materials 0 and 1 share an edge of 20 leaves; 2 has their lobe but stands apart; 3 has it
  // too but touches 0 by one corner leaf; 4 touches 1 along an edge with a sharper lobe.
  std::vector<std::vector<Eigen::Vector3i>> parts = {
      Plane(10, 20, 10, 30, 5), Plane(20, 30, 10, 30, 5), Plane(40, 50, 10, 30, 5),
      Plane(8, 10, 30, 31, 5), Plane(20, 30, 30, 40, 5)};
  std::vector<Eigen::Vector3i> cells;
  for (const auto& p : parts) cells.insert(cells.end(), p.begin(), p.end());
  const Grid g(cells);
  std::vector<uint16_t> material(g.position.size());
  for (size_t m = 0; m < parts.size(); ++m) {
    for (const auto& c : parts[m]) material[g.Index(c)] = static_cast<uint16_t>(m);
  }
  const SceneMaterial lobe = Glossy(240.0f, Eigen::Vector3f::Constant(0.7f));
  const std::vector<SceneMaterial> materials = {lobe, lobe, lobe, lobe,
                                                Glossy(1000.0f, Eigen::Vector3f::Constant(2.0f))};
  const auto groups = MaterialsToJoin(g.octree, material, materials, {});
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0], (std::vector<size_t>{0, 1}));
  // With the corner enough to touch, 3 joins the group through 0.
  MaterialJoinOptions corner;
  corner.min_touching_leaves = 1;
  const auto wider = MaterialsToJoin(g.octree, material, materials, corner);
  ASSERT_EQ(wider.size(), 1u);
  EXPECT_EQ(wider[0], (std::vector<size_t>{0, 1, 3}));
}

TEST(Visibility, ABlockerCastsAShadowAndBackFacesSeeNoLight) {
  // A floor at z = 5 cells and a roof over part of it at z = 15.
  auto cells = Plane(0, 60, 0, 60, 5);
  for (auto c : Plane(20, 40, 20, 40, 15)) cells.push_back(c);
  const Grid g(cells);
  std::vector<Eigen::Vector3f> normal(g.position.size(), Eigen::Vector3f::UnitZ());
  SceneLight overhead;
  overhead.position_m = Eigen::Vector3f(3.0f, 3.0f, 20.0f);
  SceneLight below;
  below.type = LightType::kDirectional;
  below.direction = -Eigen::Vector3f::UnitZ();
  const std::vector<SceneLight> lights = {overhead, below};
  const auto mask = LightVisibility(g.octree, g.position, normal, lights, {});
  EXPECT_EQ(mask[g.Index({30, 30, 5})], 0);   // under the roof
  EXPECT_EQ(mask[g.Index({5, 5, 5})], 1);     // open floor: the overhead light only
  EXPECT_EQ(mask[g.Index({30, 30, 15})], 1);  // the roof itself
  std::vector<bool> wanted(g.position.size(), false);
  wanted[g.Index({5, 5, 5})] = true;
  const auto some = LightVisibility(g.octree, g.position, normal, lights, {}, wanted);
  EXPECT_EQ(some[g.Index({5, 5, 5})], 1);
  EXPECT_EQ(some[g.Index({6, 5, 5})], 0);  // not traced
}

// An area light over the open floor, tilted to face one side: the leaves in front of it see it,
// those behind its plane do not, whatever the shadows.
TEST(Visibility, LeavesBehindAnAreaLightDoNotSeeIt) {
  const Grid g(Plane(0, 60, 0, 60, 5));
  const std::vector<Eigen::Vector3f> normal(g.position.size(), Eigen::Vector3f::UnitZ());
  SceneLight area;
  area.type = LightType::kArea;
  area.position_m = Eigen::Vector3f(3.0f, 3.0f, 2.0f);               // over cell (30, 30), 1.5 m up
  area.direction = Eigen::Vector3f(1.0f, 0.0f, -1.0f).normalized();  // shining down towards +x
  for (bool shadows : {true, false}) {
    VisibilityOptions o;
    o.trace_shadows = shadows;
    const std::vector<SceneLight> lights = {area};
    const auto mask = LightVisibility(g.octree, g.position, normal, lights, o);
    EXPECT_EQ(mask[g.Index({40, 30, 5})], 1) << shadows;  // in front of its plane
    EXPECT_EQ(mask[g.Index({30, 30, 5})], 1) << shadows;  // straight below: 45 degrees off
    EXPECT_EQ(mask[g.Index({5, 30, 5})], 0) << shadows;   // behind its plane
  }
}

// A floor 8 m across (voxel 0.1 m) under a roof 2 m square and 1 m above it, lit by a sphere
// light of radius 0.4 m 4 m up: the roof's shadow has a penumbra about 0.13 m wide. With the
// floor's backgrounds the Lambertian shading times the share of the disc each leaf sees (traced
// as the estimate traces it), the penumbrae give the radius back; with the point light's own
// hard shadow, no radius.
TEST(PenumbraSize, ASphereLightsPenumbraGivesItsRadiusAndAHardShadowNone) {
  SceneLight light;
  light.position_m = Eigen::Vector3f(3.0f, 3.5f, 4.55f);
  const RoofedFloor scene(light);
  const Grid& g = scene.g;
  const std::vector<size_t>& floor = scene.floor;
  const ShadowRays& rays = scene.rays;
  std::vector<Eigen::Vector3f> soft(g.position.size(), Eigen::Vector3f::Zero()), hard = soft;
  ShadingFitInput in = scene.Input(soft);
  for (size_t i : floor) {
    const double falloff =
        ShadingFalloff(light, g.position[i].cast<double>(), scene.normal[i].cast<double>());
    const double share = DiscShareSeen(rays, in, i, light, 0.4, 64);
    soft[i] = Eigen::Vector3f::Constant(static_cast<float>(0.01 + 20.0 * falloff * share));
    hard[i] = Eigen::Vector3f::Constant(
        static_cast<float>(0.01 + 20.0 * falloff * (scene.visible[i] & 1u)));
  }
  const ShadingFitOptions o;
  const PenumbraSize sized = SizeFromPenumbrae(in, floor, rays, 0, o);
  // Measured: 0.417 m, the cost 0.16 of the point light's (12 points on the disc against the
  // truth's 64), 374 leaves that may lie in a penumbra.
  EXPECT_TRUE(sized.measured);
  EXPECT_NEAR(sized.radius_m, 0.4, 0.04);
  EXPECT_LT(sized.cost_sized, 0.3 * sized.cost_point);
  EXPECT_GT(sized.penumbra_leaves, 50u);
  in.background_rgb = hard;
  const PenumbraSize point = SizeFromPenumbrae(in, floor, rays, 0, o);
  EXPECT_FALSE(point.measured);
  EXPECT_EQ(point.radius_m, 0.0);
  SceneLight sun;
  sun.type = LightType::kDirectional;
  const std::vector<SceneLight> suns = {sun};
  in.lights = suns;
  EXPECT_FALSE(SizeFromPenumbrae(in, floor, rays, 0, o).measured);  // not measured
}

// The same floor and roof under an area light facing straight down: a rectangle 1.6 m x 0.4 m
// whose long side is turned 30 degrees from the x axis, and a disc of the same area. The
// backgrounds are the area light's shading times the share of its emitter each leaf sees (256
// points). The rectangle's penumbrae are wide across its long side and narrow across its short
// one, which is what gives its shape and turn; the disc's are alike every way.
TEST(PenumbraSize, AnAreaLightsRectangleComesFromItsPenumbrae) {
  SceneLight light;
  light.type = LightType::kArea;
  light.position_m = Eigen::Vector3f(3.0f, 3.5f, 3.55f);
  light.direction = -Eigen::Vector3f::UnitZ();
  const RoofedFloor scene(light);
  const Grid& g = scene.g;
  const std::vector<size_t>& floor = scene.floor;
  const ShadowRays& rays = scene.rays;
  constexpr float kDegToRad = std::numbers::pi_v<float> / 180.0f;
  const float turn = 30.0f * kDegToRad;
  const Eigen::Vector3f long_axis(std::cos(turn), std::sin(turn), 0.0f);
  const double disc_radius_m = std::sqrt(1.6 * 0.4 / std::numbers::pi);
  std::vector<Eigen::Vector3f> rect(g.position.size(), Eigen::Vector3f::Zero()), disc = rect;
  ShadingFitInput in = scene.Input(rect);
  for (size_t i : floor) {
    const double falloff =
        ShadingFalloff(light, g.position[i].cast<double>(), scene.normal[i].cast<double>());
    const double in_rect = RectangleShareSeen(rays, in, i, light, long_axis, 0.8, 0.2, 256);
    const double in_disc = DiscShareSeen(rays, in, i, light, disc_radius_m, 256);
    rect[i] = Eigen::Vector3f::Constant(static_cast<float>(0.01 + 20.0 * falloff * in_rect));
    disc[i] = Eigen::Vector3f::Constant(static_cast<float>(0.01 + 20.0 * falloff * in_disc));
  }
  const ShadingFitOptions o;
  const PenumbraSize r = SizeFromPenumbrae(in, floor, rays, 0, o);
  // Measured: the disc 0.531 m; the rectangle 1.630 m x 0.389 m, its long side 0.3 degrees off,
  // at 0.10 of the cost of the square of its area.
  ASSERT_TRUE(r.measured);
  EXPECT_TRUE(r.rectangle.measured);
  EXPECT_NEAR(r.rectangle.long_m, 1.6, 0.1);
  EXPECT_NEAR(r.rectangle.short_m, 0.4, 0.05);
  // The long side's way, as an axis (either sign), within 3 degrees.
  EXPECT_GT(std::abs(r.rectangle.long_axis.dot(long_axis)), std::cos(3.0f * kDegToRad));
  EXPECT_LT(r.rectangle.cost, 0.3 * r.rectangle.cost_square);
  in.background_rgb = disc;
  const PenumbraSize d = SizeFromPenumbrae(in, floor, rays, 0, o);
  // Measured: the disc 0.483 m for 0.451 m; its best rectangle 0.809 m x 0.787 m, a square
  // to within the 1.25 of a rectangle.
  ASSERT_TRUE(d.measured);
  EXPECT_NEAR(d.radius_m, disc_radius_m, 0.05);
  EXPECT_FALSE(d.rectangle.measured);
  EXPECT_LT(d.rectangle.long_m, 1.1 * d.rectangle.short_m);
}

TEST(Visibility, KeepLightsRenumbersTheMaskBits) {
  std::vector<SceneLight> lights(3);
  for (int k = 0; k < 3; ++k) lights[k].position_m = Eigen::Vector3f(float(k), 0.0f, 5.0f);
  std::vector<uint8_t> masks = {0b111, 0b010, 0b100, 0b001, 0b000};
  const std::vector<SceneLight> kept = KeepLights(lights, {true, false, true}, &masks);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[1].position_m.x(), 2.0f);  // light 2 is now light 1
  EXPECT_EQ(masks, (std::vector<uint8_t>{0b11, 0b00, 0b10, 0b01, 0b00}));
}

}  // namespace
}  // namespace lumitree
