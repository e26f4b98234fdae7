#include "appearance/model_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <random>

#include "appearance/diffuse_appearance.h"
#include "appearance/global_appearance.h"
#include "appearance/intuitive_appearance.h"
#include "appearance/lobe_appearance.h"
#include "appearance/raw_appearance.h"
#include "appearance/sh_appearance.h"
#include "methods/model_reader.h"
#include "methods/registry.h"

namespace lumitree {
namespace {

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("lumitree_model_test_" + std::to_string(::getpid()) + "_" + name);
}

Model MakeRawModel() {
  std::mt19937 rng(5);
  std::normal_distribution<float> g;
  Model m;
  m.method = Method::kRaw;
  m.voxel_m = 0.02;
  m.quadtree_edge = 16;
  auto raw = std::make_unique<RawAppearance>(16, DirectionFrame());
  m.surfels = Surfels(m.voxel_m);
  for (int leaf = 0; leaf < 5; ++leaf) {
    m.position_m.emplace_back(g(rng), g(rng), g(rng));
    LeafSurface surface;
    surface.normal = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    surface.extent_m = Eigen::Vector4f(-0.01f, 0.012f, -0.003f * leaf, 0.02f);
    surface.angle_steps = static_cast<uint8_t>(50 * leaf);
    m.surfels.Add(surface);
    // Leaves 1 and 3 carry a colour term (one bit each in the mask, then 6 half floats).
    if (leaf % 2 == 1) {
      Eigen::Matrix<float, 3, 2> term;
      term << 10.0f, -3.0f, 0.5f * leaf, 7.0f, -20.0f, 1.0f;
      m.surfels.SetColourTerm(leaf, term);
    }
    m.background_rgb.emplace_back(0.1f * leaf, 0.2f, 0.3f);
    std::vector<LightFieldSample> s;
    for (int k = 0; k < leaf * 3; ++k) {
      s.push_back({Eigen::Vector3f(0.5f, 0.5f, float(k)),
                   Eigen::Vector3f(g(rng), g(rng), std::abs(g(rng))).normalized(), 0});
    }
    raw->AddLeaf(DirectionQuadtree::Build(s, DirectionFrame(), 16));
  }
  m.sample_count = 30;
  m.terms.declared = true;
  m.terms.shadow_rays = false;
  m.terms.notes = {"shadows not declared: no shadow rays traced"};
  m.appearance = std::move(raw);
  m.raw_bytes = ModelFileBytes(m);
  return m;
}

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteAll(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(ModelFile, RawRoundTripRendersIdentically) {
  const Model m = MakeRawModel();
  const auto path = TempPath("raw.lumitree");
  ASSERT_TRUE(WriteModel(path, m).ok());
  EXPECT_EQ(std::filesystem::file_size(path), ModelFileBytes(m));
  auto back = ReadModel(path);
  ASSERT_TRUE(back.ok()) << back.message();
  ASSERT_EQ(back->leaf_count(), m.leaf_count());
  EXPECT_EQ(back->method, Method::kRaw);
  EXPECT_EQ(back->voxel_m, m.voxel_m);
  EXPECT_EQ(back->terms.ToJson(), m.terms.ToJson());
  const Eigen::Vector3d dirs[] = {{0, 0, 1}, {1, 0, 0.2}, {-0.3, 0.5, 0.8}};
  for (size_t i = 0; i < m.leaf_count(); ++i) {
    EXPECT_EQ(back->position_m[i], m.position_m[i]);
    for (const auto& d : dirs)
      EXPECT_EQ(back->Radiance(i, d.normalized()), m.Radiance(i, d.normalized()));
    EXPECT_EQ(back->surfels.normal(i), m.surfels.normal(i));
    EXPECT_EQ(back->surfels.extent_m(i), m.surfels.extent_m(i));
    EXPECT_EQ(back->surfels.basis(i).u, m.surfels.basis(i).u);
    EXPECT_EQ(back->surfels.has_colour_term(i), i % 2 == 1);
    const Eigen::Vector2f uv(0.004f, -0.002f);
    EXPECT_EQ(back->surfels.ColourDetail(i, uv), m.surfels.ColourDetail(i, uv));
  }
  std::filesystem::remove(path);
}

TEST(ModelFile, DiffuseRoundTrip) {
  Model m = MakeRawModel();
  m.method = Method::kDiffuse;
  m.appearance = std::make_unique<DiffuseAppearance>();
  const auto path = TempPath("diffuse.lumitree");
  ASSERT_TRUE(WriteModel(path, m).ok());
  auto back = ReadModel(path);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->Radiance(3, Eigen::Vector3d::UnitZ()), m.background_rgb[3]);
  // The terms (flags, clip level, note count; one note of 43 bytes and its length); per leaf the
  // common 24 bytes and a 9-byte surfel; one byte of colour-term bits; two 12-byte colour terms.
  EXPECT_EQ(std::filesystem::file_size(path),
            kModelFixedBytes + 16 + 4 + 43 + 5 * (kCommonBytesPerLeaf + 9) + 1 + 2 * 12);
  std::filesystem::remove(path);
}

// Every fitted appearance survives the file: same radiance in every direction, same sizes.
TEST(ModelFile, FittedAppearancesRoundTrip) {
  std::vector<std::unique_ptr<Appearance>> appearances;
  auto lobes = std::make_unique<LobeAppearance>(Method::kPhong);
  auto per_point_auto = std::make_unique<GlobalAppearance>(Method::kAuto, std::vector<SceneLight>{},
                                                           std::vector<SceneMaterial>{}, true);
  SceneLight point, sun;
  point.position_m = Eigen::Vector3f(2.0f, -3.0f, 4.0f);
  sun.type = LightType::kDirectional;
  sun.direction = Eigen::Vector3f(0.0f, 0.6f, 0.8f);
  point.radius_m = 0.3f;  // lights with a size: the flat-topped lobe
  sun.angular_radius_rad = 0.0047f;
  SceneMaterial phong, blinn;
  phong.specular_rgb = Eigen::Vector3f(0.5f, 0.4f, 0.3f);
  phong.exponent = 120.0f;
  blinn.specular_rgb = Eigen::Vector3f(0.2f, 0.2f, 0.9f);
  blinn.exponent = 4000.0f;
  blinn.shape = LobeShape::kBlinnPhong;
  auto global =
      std::make_unique<GlobalAppearance>(Method::kGlobal, std::vector<SceneLight>{point, sun},
                                         std::vector<SceneMaterial>{phong, blinn}, false);
  // A reflected environment on the second material only.
  SceneEnvironment environment;
  environment.present = true;
  for (int k = 1; k < kEnvironmentCoefficients; ++k)
    environment.sh_rgb[k] = Eigen::Vector3f(0.01f * k, -0.02f, 0.005f * k);
  global->SetEnvironment(environment, {false, true});
  // The per-point model with the lights the diffuse shading alone gave: the lights, and no
  // leaf data (scene/shading_light_search.h).
  auto lit_per_point = std::make_unique<GlobalAppearance>(
      Method::kAuto, std::vector<SceneLight>{point, sun}, std::vector<SceneMaterial>{}, true);
  auto hybrid =
      std::make_unique<GlobalAppearance>(Method::kAuto, std::vector<SceneLight>{point},
                                         std::vector<SceneMaterial>{phong, SceneMaterial{}}, true);
  auto intuitive = std::make_unique<IntuitiveAppearance>();
  auto sh = std::make_unique<ShAppearance>(3);
  for (int leaf = 0; leaf < 5; ++leaf) {
    std::vector<PhongLobe> l;
    for (int k = 0; k < leaf % 3; ++k) {
      PhongLobe p;
      p.centre_dir = Eigen::Vector3f(0.1f * k, 0.2f, 1.0f).normalized();
      p.rgb = Eigen::Vector3f(0.5f, 0.4f, 0.3f * k);
      p.exponent = 10.0f * (k + 1) * (leaf + 1);
      l.push_back(p);
    }
    lobes->AddLeaf(l);
    per_point_auto->AddLeaf(Eigen::Vector3f::UnitZ(), GlobalAppearance::kNoMaterial, 0, l);
    lit_per_point->AddLeaf(Eigen::Vector3f::UnitZ(), GlobalAppearance::kNoMaterial, 0, l);
    const Eigen::Vector3f normal = Eigen::Vector3f(0.3f * leaf - 0.5f, 0.1f, 1.0f).normalized();
    global->AddLeaf(normal,
                    leaf == 4 ? GlobalAppearance::kNoMaterial : static_cast<uint16_t>(leaf % 2),
                    static_cast<uint8_t>(leaf % 4), l);
    hybrid->AddLeaf(normal, static_cast<uint16_t>(leaf % 2), 1, l);
    if (leaf % 2) {
      intuitive->AddLeaf(IntuitiveHighlight{{0.1f, -0.2f}, {0.3f, 0.3f, 0.2f}, 0.05f, 0.2f});
    } else {
      intuitive->AddLeaf(std::nullopt);
    }
    std::vector<float> c(48);
    for (int k = 0; k < 48; ++k) c[k] = 0.01f * k * (leaf + 1);
    sh->AddLeaf(c.data());
  }
  appearances.push_back(std::move(lobes));
  EXPECT_EQ(lit_per_point->PayloadBytes(),
            per_point_auto->PayloadBytes() + 2 * GlobalAppearance::kBytesPerLight);
  EXPECT_FALSE(lit_per_point->has_leaf_data());
  appearances.push_back(std::move(per_point_auto));
  appearances.push_back(std::move(lit_per_point));
  appearances.push_back(std::move(global));
  appearances.push_back(std::move(hybrid));
  appearances.push_back(std::move(intuitive));
  appearances.push_back(std::move(sh));
  for (auto& a : appearances) {
    Model m = MakeRawModel();
    m.method = a->method();
    m.appearance = std::move(a);
    m.appearance->AttachPositions(m.position_m, m.voxel_m);
    const auto path = TempPath(std::string(MethodName(m.method)) +
                               std::to_string(m.appearance->PayloadBytes()) + ".lumitree");
    ASSERT_TRUE(WriteModel(path, m).ok());
    EXPECT_EQ(std::filesystem::file_size(path), ModelFileBytes(m));
    auto back = ReadModel(path);
    ASSERT_TRUE(back.ok()) << back.message();
    EXPECT_EQ(back->method, m.method);
    if (const auto* g = dynamic_cast<const GlobalAppearance*>(m.appearance.get())) {
      const auto& read = dynamic_cast<const GlobalAppearance&>(*back->appearance);
      ASSERT_EQ(read.lights().size(), g->lights().size());
      for (size_t k = 0; k < g->lights().size(); ++k) {
        EXPECT_EQ(read.lights()[k].position_m, g->lights()[k].position_m);
        EXPECT_EQ(read.lights()[k].direction, g->lights()[k].direction);
      }
      EXPECT_EQ(read.materials().size(), g->materials().size());
    }
    const Eigen::Vector3d dirs[] = {{0, 0, 1}, {1, 0, 0.2}, {-0.3, 0.5, 0.8}, {0, 0, -1}};
    for (size_t i = 0; i < m.leaf_count(); ++i) {
      EXPECT_EQ(back->appearance->LobeCount(i), m.appearance->LobeCount(i));
      for (const auto& d : dirs) {
        const Eigen::Vector3f v = back->Radiance(i, d.normalized());
        EXPECT_TRUE(v.allFinite());
        EXPECT_EQ(v, m.Radiance(i, d.normalized())) << MethodName(m.method);
      }
    }
    std::filesystem::remove(path);
  }
}

TEST(ModelFile, TruncationCorruptionAndForeignFilesAreErrorsNamingTheFile) {
  const auto path = TempPath("bad.lumitree");
  ASSERT_TRUE(WriteModel(path, MakeRawModel()).ok());
  const std::string good = ReadAll(path);
  for (size_t cut : {size_t{0}, size_t{7}, size_t{31}, good.size() / 2, good.size() - 1}) {
    WriteAll(path, good.substr(0, cut));
    auto r = ReadModel(path);
    ASSERT_FALSE(r.ok()) << cut;
    EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
  }
  std::string flipped = good;
  flipped[good.size() - 3] ^= 0x40;
  WriteAll(path, flipped);
  EXPECT_NE(ReadModel(path).message().find("checksum"), std::string::npos);
  std::string version = good;
  version[8] = 99;
  WriteAll(path, version);
  EXPECT_NE(ReadModel(path).message().find("version"), std::string::npos);
  WriteAll(path, "ply\nformat binary_little_endian 1.0\n");
  EXPECT_NE(ReadModel(path).message().find("magic"), std::string::npos);
  std::filesystem::remove(path);
  EXPECT_FALSE(ReadModel(path).ok());
}

// The surfel's stored form: the extent rounds outwards to 1/32 voxel, the colour term to half
// floats per voxel, and a model whose voxel is not a positive size is refused.
TEST(ModelFile, SurfelsRoundOutwardsAndBadVoxelIsAnError) {
  Model m = MakeRawModel();
  const float step = static_cast<float>(m.voxel_m) / Surfels::kExtentSteps;
  for (size_t i = 0; i < m.leaf_count(); ++i) {
    const Eigen::Vector4f e = m.surfels.extent_m(i);
    EXPECT_LE(e(0), -0.01f + 1e-7f);
    EXPECT_GE(e(1), 0.012f - 1e-7f);
    EXPECT_LE(e(1), 0.012f + step + 1e-7f);
  }
  m.voxel_m = std::numeric_limits<double>::quiet_NaN();
  const auto path = TempPath("nan_voxel.lumitree");
  ASSERT_TRUE(WriteModel(path, m).ok());
  const auto r = ReadModel(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("voxel_m"), std::string::npos) << r.message();
  std::filesystem::remove(path);
}

// A reflected environment that is not finite is refused, naming the field and the file.
TEST(ModelFile, ANonFiniteEnvironmentIsAnError) {
  SceneLight light;
  light.position_m = Eigen::Vector3f(2.0f, -3.0f, 4.0f);
  SceneMaterial glossy;
  glossy.specular_rgb = Eigen::Vector3f(0.5f, 0.4f, 0.3f);
  glossy.exponent = 120.0f;
  auto global = std::make_unique<GlobalAppearance>(Method::kGlobal, std::vector<SceneLight>{light},
                                                   std::vector<SceneMaterial>{glossy}, false);
  Model m = MakeRawModel();
  for (size_t i = 0; i < m.leaf_count(); ++i) global->AddLeaf(Eigen::Vector3f::UnitZ(), 0, 1, {});
  SceneEnvironment env;
  env.present = true;
  env.sh_rgb[4] = Eigen::Vector3f(0.1f, std::numeric_limits<float>::quiet_NaN(), 0.0f);
  global->SetEnvironment(env, {true});
  m.method = Method::kGlobal;
  m.appearance = std::move(global);
  m.appearance->AttachPositions(m.position_m, m.voxel_m);
  const auto path = TempPath("nan_environment.lumitree");
  ASSERT_TRUE(WriteModel(path, m).ok());
  const auto r = ReadModel(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("invalid environment"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
  std::filesystem::remove(path);
}

TEST(ModelFile, FailedWriteLeavesNothing) {
  const auto dir = TempPath("no_such_dir");
  EXPECT_FALSE(WriteModel(dir / "m.lumitree", MakeRawModel()).ok());
  EXPECT_FALSE(std::filesystem::exists(dir));
}

}  // namespace
}  // namespace lumitree
