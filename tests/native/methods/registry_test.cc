// The method registry: every entry is complete and findable by name and id, the ids stored in
// model files never move, and each method keeps the promises its capabilities make, fitted
// through the registry on a synthetic glossy floor and read back through it.
#include "methods/registry.h"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>

#include "appearance/model_file.h"
#include "lightfield/synthetic_light_field.h"
#include "methods/model_reader.h"

namespace lumitree {
namespace {

TEST(MethodRegistry, EveryEntryIsCompleteAndFoundByNameAndId) {
  ASSERT_FALSE(Methods().empty());
  std::map<std::string_view, int> names;
  std::map<uint32_t, int> ids;
  for (const MethodEntry& m : Methods()) {
    EXPECT_EQ(++names[m.name], 1) << m.name;
    EXPECT_EQ(++ids[static_cast<uint32_t>(m.id)], 1) << m.name;
    EXPECT_FALSE(m.summary.empty()) << m.name;
    EXPECT_NE(m.read, nullptr) << m.name;
    EXPECT_NE(m.fit, nullptr) << m.name;
    EXPECT_EQ(FindMethod(m.name), &m);
    EXPECT_EQ(FindMethod(m.id), &m);
    EXPECT_EQ(MethodName(m.id), m.name);
  }
  EXPECT_NE(FindMethod(kDefaultMethod), nullptr);
  EXPECT_EQ(FindMethod("Auto"), nullptr);
  EXPECT_EQ(FindMethod(static_cast<Method>(4096)), nullptr);
  EXPECT_EQ(MethodName(static_cast<Method>(4096)), "unknown");
}

// Model files store these ids (appearance/method.h): a change here would misread every file
// written before it.
TEST(MethodRegistry, StoredIdsNeverMove) {
  const std::map<std::string_view, uint32_t> stored = {
      {"raw", 0}, {"diffuse", 1}, {"intuitive", 2}, {"phong", 3},
      {"sh2", 4}, {"sh3", 5},     {"global", 6},    {"auto", 7}};
  for (const auto& [name, id] : stored) {
    const MethodEntry* m = FindMethod(name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_EQ(static_cast<uint32_t>(m->id), id) << name;
  }
}

TEST(MethodRegistry, JsonListsEveryMethodInTableOrder) {
  const nlohmann::json j = MethodsJson();
  EXPECT_EQ(j.at("default"), kDefaultMethod);
  ASSERT_EQ(j.at("methods").size(), Methods().size());
  for (size_t i = 0; i < Methods().size(); ++i) {
    const nlohmann::json& e = j["methods"][i];
    const MethodEntry& m = Methods()[i];
    EXPECT_EQ(e.at("name"), m.name);
    EXPECT_EQ(e.at("id"), static_cast<uint32_t>(m.id));
    EXPECT_EQ(e.at("capabilities").at("scene_fit"), m.capabilities.scene_fit);
    EXPECT_EQ(e.at("capabilities").at("phong_lobes"), m.capabilities.phong_lobes);
    EXPECT_EQ(e.at("capabilities").at("normal_axis"), m.capabilities.normal_axis);
    EXPECT_EQ(e.at("capabilities").at("reference"), m.capabilities.reference);
  }
}

TEST(MethodRegistry, NormalQuadtreeAxisOnlyWhereTheMethodCanStoreIt) {
  FitOptions fit;
  fit.quadtree_axis = QuadtreeAxis::kNormal;
  for (const MethodEntry& m : Methods()) {
    const Status s = CheckMethodOptions(m, fit);
    EXPECT_EQ(s.ok(), m.capabilities.normal_axis) << m.name;
    if (!s.ok()) EXPECT_NE(s.message().find(std::string(m.name)), std::string::npos);
  }
  fit.quadtree_axis = QuadtreeAxis::kWorldZ;
  for (const MethodEntry& m : Methods()) EXPECT_TRUE(CheckMethodOptions(m, fit).ok()) << m.name;
}

// An id no entry has is refused by the reader with one error naming the file and the field.
TEST(MethodRegistry, ModelOfAnUnknownMethodIsRefused) {
  const testing::GlossyFloor floor;
  const LightField lf = floor.Build();
  FitOptions fit;
  fit.progress = false;
  MethodFitReport report;
  auto model = FindMethod("diffuse")->fit(lf, fit, GlobalFitOptions{}, &report);
  ASSERT_TRUE(model.ok()) << model.message();
  auto bytes = EncodeModel("floor.lumitree", model.value());
  ASSERT_TRUE(bytes.ok());
  std::string changed = bytes.value();
  changed[12] = 99;  // the u32 method id at offset 12; the checksum covers only the payload
  const auto back = DecodeModel(changed, "floor.lumitree");
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.message().find("floor.lumitree: method: unknown value 99"), std::string::npos)
      << back.message();
}

// Root-mean-square error of the model over the light field's own samples, per channel.
double SampleRms(const Model& m, const LightField& lf) {
  double sum = 0.0;
  for (size_t leaf = 0; leaf < lf.leaf_count(); ++leaf) {
    for (const LightFieldSample& s : lf.SamplesOf(leaf)) {
      const Eigen::Vector3f e = m.Radiance(leaf, s.dir_to_camera().cast<double>()) - s.rgb();
      sum += e.squaredNorm();
    }
  }
  return std::sqrt(sum / (3.0 * lf.samples.size()));
}

class EveryMethod : public ::testing::TestWithParam<std::string_view> {};

TEST_P(EveryMethod, FitsTheFloorReadsBackAndKeepsItsCapabilities) {
  const MethodEntry& method = *FindMethod(GetParam());
  const testing::GlossyFloor floor;
  const LightField lf = floor.Build();
  FitOptions fit;
  fit.method = method.id;
  fit.progress = false;
  fit.threads = 1;
  MethodFitReport report;
  auto model = method.fit(lf, fit, GlobalFitOptions{}, &report);
  ASSERT_TRUE(model.ok()) << model.message();
  ASSERT_EQ(model->method, method.id);
  ASSERT_EQ(model->leaf_count(), lf.leaf_count());

  // Read back through the registry: the same bytes again, the same colours.
  auto bytes = EncodeModel("floor.lumitree", model.value());
  ASSERT_TRUE(bytes.ok());
  auto back = DecodeModel(bytes.value(), "floor.lumitree");
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(EncodeModel("floor.lumitree", back.value()).value(), bytes.value());
  const Eigen::Vector3d dirs[] = {{0, 0, 1}, {-1, 0, 0}, {0.48, -0.6, 0.64}};
  for (size_t leaf = 0; leaf < model->leaf_count(); ++leaf) {
    for (const auto& d : dirs) EXPECT_EQ(back->Radiance(leaf, d), model->Radiance(leaf, d));
  }

  // phong_lobes: the PLY has lobe columns, and the floor's highlight is stored as lobes
  // (intuitive counts its plateau highlights as lobes too, without Phong columns).
  size_t lobes = 0;
  for (size_t leaf = 0; leaf < model->leaf_count(); ++leaf) {
    lobes += model->appearance->LobeCount(leaf);
  }
  const auto columns = model->appearance->PlyFloatNames();
  const bool has_lobe_columns =
      std::find(columns.begin(), columns.end(), "lobe0_exponent") != columns.end();
  EXPECT_EQ(has_lobe_columns, method.capabilities.phong_lobes);
  if (method.capabilities.phong_lobes) EXPECT_GT(lobes, 0u);
  // scene_fit: the floor's one light is found.
  if (method.capabilities.scene_fit) EXPECT_EQ(report.global.lights.size(), 1u);

  // Every method but diffuse follows the highlight closer than the background colour alone
  // (measured: diffuse 0.122; sh2 0.077, the weakest of the others).
  const double rms = SampleRms(model.value(), lf);
  MethodFitReport diffuse_report;
  const double diffuse_rms = SampleRms(
      FindMethod("diffuse")->fit(lf, fit, GlobalFitOptions{}, &diffuse_report).value(), lf);
  std::printf("%s: sample RMS %.4f, diffuse %.4f, %zu lobes\n", std::string(method.name).c_str(),
              rms, diffuse_rms, lobes);
  if (method.name != "diffuse") EXPECT_LT(rms, diffuse_rms) << method.name;
}

std::vector<std::string_view> MethodNamesList() {
  std::vector<std::string_view> names;
  for (const MethodEntry& m : Methods()) names.push_back(m.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryMethod, ::testing::ValuesIn(MethodNamesList()),
                         [](const auto& info) { return std::string(info.param); });

}  // namespace
}  // namespace lumitree
