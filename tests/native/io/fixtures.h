// Tiny datasets written on the fly for the I/O tests.
#pragma once

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace lumitree::testing {

// Removes every folder FreshDir made when the test program exits, so runs leave nothing in /tmp.
struct FreshDirs {
  std::vector<std::filesystem::path> made;
  ~FreshDirs() {
    std::error_code ec;
    for (const auto& d : made) std::filesystem::remove_all(d, ec);
  }
};

inline std::filesystem::path FreshDir(const std::string& name) {
  static FreshDirs dirs;
  auto dir = std::filesystem::temp_directory_path() /
             ("lumitree_io_test_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  dirs.made.push_back(dir);
  std::filesystem::create_directories(dir / "train");
  return dir;
}

// A w x h multilayer-style EXR with the given channel names; every channel holds `value`, except
// Combined.A = 1 and Depth.Z = `depth`.
inline void WriteExr(const std::filesystem::path& path, int w, int h,
                     const std::vector<std::string>& channels, float value = 0.5f,
                     float depth = 2.0f) {
  OIIO::ImageSpec spec(w, h, static_cast<int>(channels.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames = channels;
  std::vector<float> px(static_cast<size_t>(w) * h * channels.size(), value);
  for (size_t c = 0; c < channels.size(); ++c) {
    const bool alpha = channels[c].ends_with(".A");
    const bool z = channels[c].ends_with(".Z");
    for (size_t p = 0; p < static_cast<size_t>(w) * h; ++p) {
      if (alpha) px[p * channels.size() + c] = 1.0f;
      if (z) px[p * channels.size() + c] = depth;
    }
  }
  auto out = OIIO::ImageOutput::create(path.string());
  out->open(path.string(), spec);
  out->write_image(OIIO::TypeDesc::FLOAT, px.data());
  out->close();
}

inline const std::vector<std::string> kViewChannels = {
    "ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A",
    "ViewLayer.Depth.Z"};

inline nlohmann::json Transforms(int w, int h, int frames) {
  nlohmann::json doc = {{"w", w},        {"h", h},        {"fl_x", 4.0},          {"fl_y", 4.0},
                        {"cx", w / 2.0}, {"cy", h / 2.0}, {"camera_angle_x", 1.0}};
  doc["lumitree"] = {{"format_version", 1},
                     {"depth", {{"semantics", "planar"}, {"background_sentinel", 1e10}}},
                     {"alpha_threshold", 0.5}};
  for (int i = 0; i < frames; ++i) {
    nlohmann::json m = {{1, 0, 0, 0.1 * i}, {0, 1, 0, 0}, {0, 0, 1, 5}, {0, 0, 0, 1}};
    doc["frames"].push_back({{"file_path", "train/" + std::to_string(i) + ".exr"},
                             {"split", "train"},
                             {"transform_matrix", m}});
  }
  return doc;
}

inline void WriteJson(const std::filesystem::path& path, const nlohmann::json& doc) {
  std::ofstream(path) << doc.dump();
}

}  // namespace lumitree::testing
