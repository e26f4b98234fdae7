#include "io/dataset.h"

#include <gtest/gtest.h>

#include "io/fixtures.h"

namespace lumitree {
namespace {

using testing::FreshDir;
using testing::Transforms;
using testing::WriteJson;

TEST(LoadDataset, ReadsCamerasAndConventions) {
  const auto dir = FreshDir("good");
  auto doc = Transforms(4, 3, 2);
  doc["frames"][1]["split"] = "test";
  doc["frames"][1]["fl_x"] = 7.0;  // per-frame intrinsics override the shared ones
  WriteJson(dir / "transforms.json", doc);
  auto ds = LoadDataset(dir);
  ASSERT_TRUE(ds.ok()) << ds.message();
  ASSERT_EQ(ds->frames.size(), 2u);
  EXPECT_EQ(ds->Split("train").size(), 1u);
  EXPECT_EQ(ds->frames[0].camera.width_px, 4);
  EXPECT_EQ(ds->frames[1].camera.fl_x_px, 7.0);
  EXPECT_EQ(ds->frames[1].camera.fl_y_px, 4.0);
  EXPECT_NEAR(ds->frames[1].camera.CentreInWorld().x(), 0.1, 1e-12);
}

struct BadCase {
  const char* name;
  void (*mutate)(nlohmann::json&);
  const char* field;  // expected in the message
};

class LoadDatasetBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(LoadDatasetBad, FailsWithFileAndField) {
  const auto dir = FreshDir(GetParam().name);
  auto doc = Transforms(4, 3, 2);
  GetParam().mutate(doc);
  WriteJson(dir / "transforms.json", doc);
  auto ds = LoadDataset(dir);
  ASSERT_FALSE(ds.ok());
  EXPECT_NE(ds.message().find("transforms.json"), std::string::npos) << ds.message();
  EXPECT_NE(ds.message().find(GetParam().field), std::string::npos) << ds.message();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, LoadDatasetBad,
    ::testing::Values(
        BadCase{"version", [](nlohmann::json& d) { d["lumitree"]["format_version"] = 7; },
                "lumitree.format_version"},
        BadCase{"nolumitree", [](nlohmann::json& d) { d.erase("lumitree"); }, "lumitree"},
        BadCase{"notrain",
                [](nlohmann::json& d) {
                  for (auto& f : d["frames"]) f["split"] = "test";
                },
                "no train views"},
        BadCase{"nanmatrix",
                [](nlohmann::json& d) { d["frames"][1]["transform_matrix"][0][3] = nullptr; },
                "frames[1].transform_matrix[0][3]"},
        BadCase{"scaled", [](nlohmann::json& d) { d["frames"][0]["transform_matrix"][0][0] = 2.0; },
                "frames[0].transform_matrix"},
        BadCase{"nofocal", [](nlohmann::json& d) { d.erase("fl_x"); }, "fl_x"},
        BadCase{"width", [](nlohmann::json& d) { d["w"] = 0; }, "w:"},
        BadCase{"split", [](nlohmann::json& d) { d["frames"][0]["split"] = "val"; },
                "frames[0].split"},
        // Values that once reached a throwing accessor, a wrapped integer or a NaN cast.
        BadCase{"splitnumber", [](nlohmann::json& d) { d["frames"][0]["split"] = 3; },
                "frames[0].split: expected a string"},
        BadCase{"kindlist",
                [](nlohmann::json& d) {
                  d["frames"][1]["kind"] = {1, 2};
                },
                "frames[1].kind: expected a string"},
        BadCase{"versionwraps",
                [](nlohmann::json& d) { d["lumitree"]["format_version"] = 4294967297ull; },
                "lumitree.format_version"},
        BadCase{
            "versionhuge",
            [](nlohmann::json& d) { d["lumitree"]["format_version"] = 18446744073709551615ull; },
            "lumitree.format_version"},
        BadCase{"widthwraps", [](nlohmann::json& d) { d["w"] = 4294967344ll; }, "w: expected"},
        BadCase{"widthfloat", [](nlohmann::json& d) { d["w"] = 4.5; }, "w: expected an integer"},
        BadCase{"hugeview",
                [](nlohmann::json& d) {
                  d["w"] = 65536;
                  d["h"] = 65536;
                },
                "per view"},
        BadCase{"framewidth", [](nlohmann::json& d) { d["frames"][1]["w"] = -4; }, "frames[1].w"},
        BadCase{"frameheight", [](nlohmann::json& d) { d["frames"][1]["h"] = 0; }, "frames[1].h"},
        BadCase{"framefocal", [](nlohmann::json& d) { d["frames"][0]["fl_x"] = -2.0; },
                "frames[0].fl_x"},
        BadCase{"framefocaly", [](nlohmann::json& d) { d["frames"][0]["fl_y"] = 0.0; },
                "frames[0].fl_y"},
        BadCase{"hugefocal", [](nlohmann::json& d) { d["fl_x"] = 1e300; }, "fl_x: expected"},
        BadCase{"principal", [](nlohmann::json& d) { d["cx"] = "2"; }, "cx: expected a number"},
        BadCase{"alphazero", [](nlohmann::json& d) { d["lumitree"]["alpha_threshold"] = 0.0; },
                "lumitree.alpha_threshold"},
        BadCase{"alphaabove", [](nlohmann::json& d) { d["lumitree"]["alpha_threshold"] = 1.5; },
                "lumitree.alpha_threshold"},
        BadCase{"sentinel",
                [](nlohmann::json& d) { d["lumitree"]["depth"]["background_sentinel"] = -1.0; },
                "lumitree.depth.background_sentinel"},
        BadCase{"semantics",
                [](nlohmann::json& d) { d["lumitree"]["depth"]["semantics"] = "radial"; },
                "lumitree.depth.semantics"},
        BadCase{"bottomrow",
                [](nlohmann::json& d) { d["frames"][0]["transform_matrix"][3][2] = 0.5; },
                "frames[0].transform_matrix[3]"},
        BadCase{"farcamera",
                [](nlohmann::json& d) { d["frames"][0]["transform_matrix"][0][3] = 1e12; },
                "frames[0].transform_matrix[0][3]"},
        BadCase{"framepath", [](nlohmann::json& d) { d["frames"][0]["file_path"] = 12; },
                "frames[0].file_path"},
        BadCase{"framepathnul",
                [](nlohmann::json&
                       d) { d["frames"][0]["file_path"] = std::string("train/000.exr\0x", 15); },
                "frames[0].file_path: contains a control character"},
        BadCase{"framesobject", [](nlohmann::json& d) { d["frames"] = {{"a", 1}}; },
                "frames: expected a list"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(LoadDataset, NumbersBeyondDoubleRangeAreInvalidJson) {
  // nlohmann reports 1e400 as out_of_range, not as a parse error; both are one message.
  auto ds = ParseDataset("{\"fl_x\": 1e400}", "/d", "/d/transforms.json");
  ASSERT_FALSE(ds.ok());
  EXPECT_NE(ds.message().find("/d/transforms.json: not valid JSON"), std::string::npos)
      << ds.message();
}

TEST(LoadDataset, TransformsThatIsAFolder) {
  const auto dir = FreshDir("folder");
  std::filesystem::create_directories(dir / "transforms.json");
  auto ds = LoadDataset(dir);
  ASSERT_FALSE(ds.ok());
  EXPECT_NE(ds.message().find("transforms.json: is a directory"), std::string::npos)
      << ds.message();
}

TEST(LoadDataset, MissingAndMalformedFiles) {
  auto missing = LoadDataset("/nonexistent/lumitree/dataset");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("/nonexistent/lumitree/dataset"), std::string::npos);
  const auto dir = FreshDir("malformed");
  EXPECT_FALSE(LoadDataset(dir).ok());                       // folder without transforms.json
  std::ofstream(dir / "transforms.json") << "{\"w\": NaN}";  // Python's json writes NaN like this
  auto bad = LoadDataset(dir);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("not valid JSON"), std::string::npos);
}

}  // namespace
}  // namespace lumitree
