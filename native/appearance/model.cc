#include "appearance/model.h"

#include "appearance/diffuse_appearance.h"
#include "appearance/global_appearance.h"
#include "appearance/intuitive_appearance.h"
#include "appearance/lobe_appearance.h"
#include "appearance/raw_appearance.h"
#include "appearance/sh_appearance.h"

namespace lumitree {

std::string_view MethodName(Method m) {
  switch (m) {
    case Method::kRaw:
      return "raw";
    case Method::kDiffuse:
      return "diffuse";
    case Method::kIntuitive:
      return "intuitive";
    case Method::kPhong:
      return "phong";
    case Method::kSh2:
      return "sh2";
    case Method::kSh3:
      return "sh3";
    case Method::kGlobal:
      return "global";
    case Method::kAuto:
      return "auto";
  }
  return "unknown";
}

std::optional<Method> ParseMethod(std::string_view name) {
  for (uint32_t v = 0; v <= static_cast<uint32_t>(Method::kAuto); ++v) {
    if (MethodName(static_cast<Method>(v)) == name) return static_cast<Method>(v);
  }
  return std::nullopt;
}

Result<std::unique_ptr<Appearance>> DeserializeAppearance(Method method, ByteReader& in,
                                                          size_t leaf_count) {
  switch (method) {
    case Method::kRaw:
      return RawAppearance::Deserialize(in, leaf_count);
    case Method::kDiffuse:
      return std::unique_ptr<Appearance>(new DiffuseAppearance());
    case Method::kPhong:
      return LobeAppearance::Deserialize(method, in, leaf_count);
    case Method::kGlobal:
    case Method::kAuto:
      return GlobalAppearance::Deserialize(method, in, leaf_count);
    case Method::kIntuitive:
      return IntuitiveAppearance::Deserialize(in, leaf_count);
    case Method::kSh2:
      return ShAppearance::Deserialize(2, in, leaf_count);
    case Method::kSh3:
      return ShAppearance::Deserialize(3, in, leaf_count);
    default:
      return Status::Error("method " + std::string(MethodName(method)) +
                           " is not readable by this version");
  }
}

}  // namespace lumitree
