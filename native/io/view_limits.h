// The largest view lumitree reads (native/README.md, "Inputs"): checked in transforms.json and in
// each EXR header before any pixel buffer is sized, so that every per-view size is a small
// multiple of a number far from overflow.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "util/status.h"

namespace lumitree {

inline constexpr int64_t kMaxViewSidePx = 1 << 16;
inline constexpr int64_t kMaxViewPixels = int64_t{1} << 26;  // 8192 x 8192
inline constexpr int kMaxViewChannels = 1024;  // Blender's multilayer files with every pass: ~60

// The one error line for an image file whose size (from its header) lies outside the limits.
inline Status CheckViewSize(const std::filesystem::path& path, int64_t width, int64_t height) {
  if (width > 0 && height > 0 && width <= kMaxViewSidePx && height <= kMaxViewSidePx &&
      width * height <= kMaxViewPixels) {
    return Status::Ok();
  }
  return Status::Error(path.string() + ": image size " + std::to_string(width) + "x" +
                       std::to_string(height) + " outside the allowed [1, " +
                       std::to_string(kMaxViewSidePx) + "] per side and " +
                       std::to_string(kMaxViewPixels) + " pixels");
}

}  // namespace lumitree
