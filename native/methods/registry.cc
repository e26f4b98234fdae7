#include "methods/registry.h"

#include <nlohmann/json.hpp>

#include "appearance/diffuse_appearance.h"
#include "appearance/global_appearance.h"
#include "appearance/intuitive_appearance.h"
#include "appearance/lobe_appearance.h"
#include "appearance/raw_appearance.h"
#include "appearance/sh_appearance.h"
#include "fit/leaf_fitter.h"

namespace lumitree {
namespace {

using AppearanceResult = Result<std::unique_ptr<Appearance>>;

// A per-point method: FitModel with the method's leaf fitter.
template <LeafFitterFactory make_fitter>
Result<Model> FitPerPoint(const LightField& lf, const FitOptions& fit, const GlobalFitOptions&,
                          MethodFitReport* report) {
  return FitModel(lf, fit, make_fitter, &report->fit);
}

// A scene-fit method: the stages of scene/global_fit.h, which differ for global and auto.
template <Method id>
Result<Model> FitScene(const LightField& lf, const FitOptions& fit, const GlobalFitOptions& global,
                       MethodFitReport* report) {
  FitOptions options = fit;
  options.method = id;
  return FitGlobalModel(lf, options, global, &report->fit, &report->global);
}

constexpr MethodCapabilities kPerPoint{};
constexpr MethodCapabilities kPerPointLobes{.phong_lobes = true};
constexpr MethodCapabilities kOneFrame{.normal_axis = false};
constexpr MethodCapabilities kScene{.scene_fit = true, .phong_lobes = true};

const MethodEntry kMethods[] = {
    {Method::kAuto, "auto",
     "per leaf the fewest Phong lobes its samples call for, and the global lobes where it finds "
     "lights",
     kScene,
     [](ByteReader& in, size_t n) { return GlobalAppearance::Deserialize(Method::kAuto, in, n); },
     FitScene<Method::kAuto>},
    {Method::kPhong, "phong", "a Phong lobe per detected highlight (the thesis, §3.3)",
     kPerPointLobes,
     [](ByteReader& in, size_t n) { return LobeAppearance::Deserialize(Method::kPhong, in, n); },
     FitPerPoint<MakePhongFitter>},
    {Method::kIntuitive, "intuitive", "at most one plateau highlight per leaf (the thesis, §3.2)",
     kOneFrame, [](ByteReader& in, size_t n) { return IntuitiveAppearance::Deserialize(in, n); },
     FitPerPoint<MakeIntuitiveFitter>},
    {Method::kDiffuse, "diffuse", "the background colour only (the thesis, §3.2.1)", kPerPoint,
     [](ByteReader&, size_t) { return AppearanceResult(std::make_unique<DiffuseAppearance>()); },
     FitPerPoint<MakeDiffuseFitter>},
    {Method::kSh2, "sh2", "spherical harmonics of degree 2 per leaf (the peer)", kPerPoint,
     [](ByteReader& in, size_t n) { return ShAppearance::Deserialize(2, in, n); },
     FitPerPoint<MakeSh2Fitter>},
    {Method::kSh3, "sh3", "spherical harmonics of degree 3 per leaf (the peer)", kPerPoint,
     [](ByteReader& in, size_t n) { return ShAppearance::Deserialize(3, in, n); },
     FitPerPoint<MakeSh3Fitter>},
    {Method::kRaw,
     "raw",
     "keeps the direction quadtrees, the uncompressed reference",
     {.normal_axis = false, .reference = true},
     [](ByteReader& in, size_t n) { return RawAppearance::Deserialize(in, n); },
     FitPerPoint<MakeRawFitter>},
    {Method::kGlobal, "global",
     "lights, normals and materials shared across leaves, with highlights even where no view "
     "looked",
     kScene,
     [](ByteReader& in, size_t n) { return GlobalAppearance::Deserialize(Method::kGlobal, in, n); },
     FitScene<Method::kGlobal>},
};

}  // namespace

std::span<const MethodEntry> Methods() { return kMethods; }

const MethodEntry* FindMethod(std::string_view name) {
  for (const MethodEntry& m : kMethods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

const MethodEntry* FindMethod(Method id) {
  for (const MethodEntry& m : kMethods) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

std::string_view MethodName(Method id) {
  const MethodEntry* m = FindMethod(id);
  return m ? m->name : "unknown";
}

std::string MethodNames() {
  std::string names;
  for (const MethodEntry& m : kMethods) names += (names.empty() ? "" : ", ") + std::string(m.name);
  return names;
}

std::string MethodsHelp() {
  std::string help = "appearance model (`lumitree methods` lists them with their capabilities):";
  for (const MethodEntry& m : kMethods) {
    help += std::string(&m == kMethods ? " " : "; ") + std::string(m.name) + ": " +
            std::string(m.summary);
  }
  return help;
}

nlohmann::json MethodsJson() {
  nlohmann::json list = nlohmann::json::array();
  for (const MethodEntry& m : kMethods) {
    const MethodCapabilities& c = m.capabilities;
    list.push_back({{"name", m.name},
                    {"id", static_cast<uint32_t>(m.id)},
                    {"summary", m.summary},
                    {"capabilities",
                     {{"scene_fit", c.scene_fit},
                      {"phong_lobes", c.phong_lobes},
                      {"normal_axis", c.normal_axis},
                      {"reference", c.reference}}}});
  }
  return {{"default", kDefaultMethod}, {"methods", list}};
}

Status CheckMethodOptions(const MethodEntry& method, const FitOptions& fit) {
  if (fit.quadtree_axis == QuadtreeAxis::kNormal && !method.capabilities.normal_axis) {
    return Status::Error("--quadtree-axis normal: not for --method " + std::string(method.name) +
                         " (it stores disk coordinates in the one +Z frame)");
  }
  return Status::Ok();
}

}  // namespace lumitree
