// The largest view lumitree reads (native/README.md, "Inputs"): checked in transforms.json and in
// each EXR header before any pixel buffer is sized, so that every per-view size is a small
// multiple of a number far from overflow.
#pragma once

#include <cstdint>

namespace lumitree {

inline constexpr int64_t kMaxViewSidePx = 1 << 16;
inline constexpr int64_t kMaxViewPixels = int64_t{1} << 26;  // 8192 x 8192
inline constexpr int kMaxViewChannels = 1024;  // Blender's multilayer files with every pass: ~60

}  // namespace lumitree
