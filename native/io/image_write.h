// Writing rendered views: a linear float EXR (RGBA) and an sRGB 8-bit PNG preview, both atomic.
#pragma once

#include <filesystem>
#include <vector>

#include "util/status.h"

namespace lumitree {

struct RgbaImage {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;  // linear, 4 per pixel, row-major from the top-left
};

Status WriteExr(const std::filesystem::path& path, const RgbaImage& image);
// sRGB-encoded, alpha kept.
Status WritePng(const std::filesystem::path& path, const RgbaImage& image);
// Reads back an EXR written by WriteExr (or any EXR with R, G, B and perhaps A) as linear RGBA;
// alpha is 1 where the file has none.
Result<RgbaImage> ReadRgba(const std::filesystem::path& path);

}  // namespace lumitree
