#pragma once

#include <cstdint>

namespace lumitree {

// The id of a `lumitree reconstruct --method`, stored in model files: never renumber or reuse one.
// These are the built-in methods; the method registry (methods/registry.h) gives each its name,
// fitter and reader, and a new method may take any unused value there without an enumerator.
enum class Method : uint32_t {
  kRaw = 0,        // keep the direction quadtrees: the uncompressed reference
  kDiffuse = 1,    // background colour only (the thesis, §3.2.1)
  kIntuitive = 2,  // the thesis, §3.2
  kPhong = 3,      // the thesis, §3.3
  kSh2 = 4,
  kSh3 = 5,
  kGlobal = 6,
  kAuto = 7,
};

}  // namespace lumitree
