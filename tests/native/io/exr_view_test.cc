#include "io/exr_view.h"

#include <gtest/gtest.h>

#include <fstream>

#include "io/fixtures.h"

namespace lumitree {
namespace {

using testing::FreshDir;
using testing::kViewChannels;
using testing::WriteExr;

TEST(ReadViewExr, FindsChannelsBySuffixWhateverTheLayerName) {
  const auto dir = FreshDir("exr_ok");
  std::vector<std::string> spaced;
  for (const auto& c : kViewChannels) spaced.push_back("View Layer." + c.substr(10));
  spaced.push_back("View Layer.GlossDir.R");
  WriteExr(dir / "a.exr", 3, 2, spaced, 0.25f, 4.0f);
  ViewReadOptions o;
  o.want_glossy = true;
  auto v = ReadViewExr(dir / "a.exr", o, 3, 2);
  ASSERT_TRUE(v.ok()) << v.message();
  EXPECT_EQ(v->Rgb(5), Eigen::Vector3f::Constant(0.25f));
  EXPECT_EQ(v->alpha[0], 1.0f);
  EXPECT_EQ(v->depth_m[4], 4.0f);
  ASSERT_EQ(v->glossy.size(), 18u);
  EXPECT_EQ(v->glossy[0], 0.25f);  // GlossDir.R; the absent channels count as 0
  EXPECT_EQ(v->glossy[1], 0.0f);
}

TEST(ReadViewExr, ErrorsNameTheFileAndTheChannel) {
  const auto dir = FreshDir("exr_bad");
  // Missing depth / alpha.
  WriteExr(dir / "nodepth.exr", 2, 2,
           {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B",
            "ViewLayer.Combined.A"});
  auto r = ReadViewExr(dir / "nodepth.exr", {}, 2, 2);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("nodepth.exr: channel Depth.Z: missing"), std::string::npos)
      << r.message();
  WriteExr(dir / "noalpha.exr", 2, 2,
           {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B",
            "ViewLayer.Depth.Z"});
  r = ReadViewExr(dir / "noalpha.exr", {}, 2, 2);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("Combined.A: missing"), std::string::npos) << r.message();
  // Size disagrees with transforms.json.
  WriteExr(dir / "size.exr", 3, 2, kViewChannels);
  r = ReadViewExr(dir / "size.exr", {}, 4, 2);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("disagrees with transforms.json"), std::string::npos) << r.message();
  // NaN in a pixel.
  WriteExr(dir / "nan.exr", 2, 2, kViewChannels, std::nanf(""));
  r = ReadViewExr(dir / "nan.exr", {}, 2, 2);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("NaN at pixel (0, 0)"), std::string::npos) << r.message();
  // +Inf depth is background, not an error; Inf colour is.
  WriteExr(dir / "infdepth.exr", 2, 2, kViewChannels, 0.5f, INFINITY);
  EXPECT_TRUE(ReadViewExr(dir / "infdepth.exr", {}, 2, 2).ok());
  WriteExr(dir / "infcolour.exr", 2, 2, kViewChannels, INFINITY);
  EXPECT_FALSE(ReadViewExr(dir / "infcolour.exr", {}, 2, 2).ok());
  // Missing and truncated files.
  r = ReadViewExr(dir / "absent.exr", {}, 2, 2);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("absent.exr: missing file"), std::string::npos);
  WriteExr(dir / "full.exr", 64, 64, kViewChannels);
  std::ifstream in(dir / "full.exr", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  for (size_t cut : {size_t{10}, bytes.size() / 2, bytes.size() - 8}) {
    std::ofstream(dir / "cut.exr", std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(cut));
    r = ReadViewExr(dir / "cut.exr", {}, 64, 64);
    ASSERT_FALSE(r.ok()) << cut;
    EXPECT_NE(r.message().find("cut.exr"), std::string::npos) << r.message();
  }
}

}  // namespace
}  // namespace lumitree
