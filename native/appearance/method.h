#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace lumitree {

// `lumitree reconstruct --method` (README.md, "Methods"). Values are stored in model files: never
// renumber. raw and diffuse exist now; the fitted methods come with their issues.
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

std::string_view MethodName(Method m);
std::optional<Method> ParseMethod(std::string_view name);

}  // namespace lumitree
