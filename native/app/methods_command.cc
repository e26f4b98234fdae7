#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "methods/registry.h"

namespace lumitree {

Status RunMethods(const MethodsOptions& o) {
  if (o.json) {
    std::printf("%s\n", MethodsJson().dump(2).c_str());
    return Status::Ok();
  }
  for (const MethodEntry& m : Methods()) {
    const MethodCapabilities& c = m.capabilities;
    std::string tags;
    for (const auto& [on, tag] :
         {std::pair{m.name == kDefaultMethod, "default"}, std::pair{c.scene_fit, "scene fit"},
          std::pair{c.phong_lobes, "Phong lobes"}, std::pair{!c.normal_axis, "+Z quadtrees only"},
          std::pair{c.reference, "reference"}}) {
      if (on) tags += std::string(tags.empty() ? " [" : ", ") + tag;
    }
    if (!tags.empty()) tags += "]";
    std::printf("%-10s %.*s%s\n", std::string(m.name).c_str(), int(m.summary.size()),
                m.summary.data(), tags.c_str());
  }
  return Status::Ok();
}

}  // namespace lumitree
