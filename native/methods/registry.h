// The method registry (native/README.md, "Methods"): every `--method` in one table, with all the
// rest of lumitree knows of it. Parsing and `--help`, the model reader, `info`, `lumitree methods
// --json` (which the Blender panel, the sweep and the tests read) all go through it, so a new
// method is one entry here plus its own files: an appearance, a reader and a fit.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <span>
#include <string>
#include <string_view>

#include "appearance/model_file.h"
#include "fit/fit_model.h"
#include "scene/global_fit.h"

namespace lumitree {

// What callers may rely on without knowing the method by name.
struct MethodCapabilities {
  // Fits lights, normals and materials shared across leaves (scene/global_fit.h), and reports
  // them in --timings and the summary.
  bool scene_fit = false;
  // Stores highlights as Phong lobes: the PLY's lobe columns, `info`'s lobe counts and the
  // Blender material's moving highlights.
  bool phong_lobes = false;
  // May build its quadtrees about the leaf normal (--quadtree-axis normal); false for methods
  // that store disk coordinates in one +Z frame for every leaf.
  bool normal_axis = true;
  // Keeps every direction sample: the uncompressed reference the others are measured against.
  bool reference = false;
};

// What a method's fit reports beside the model; `global` is filled by scene_fit methods only.
struct MethodFitReport {
  FitReport fit;
  GlobalFitReport global;
};

// Fits the method's model to a light field.
using MethodFit = Result<Model> (*)(const LightField& light_field, const FitOptions& fit,
                                    const GlobalFitOptions& global, MethodFitReport* report);

struct MethodEntry {
  Method id;                 // stored in model files: never renumber or reuse one
  std::string_view name;     // the --method word
  std::string_view summary;  // one clause for --help, `lumitree methods` and the Blender panel
  MethodCapabilities capabilities;
  AppearanceReader read;  // the method's payload in a model file
  MethodFit fit;
};

inline constexpr std::string_view kDefaultMethod = "auto";

// Every method, in the order `--help` and the Blender panel list them.
std::span<const MethodEntry> Methods();
// Null when no method has that name or id.
const MethodEntry* FindMethod(std::string_view name);
const MethodEntry* FindMethod(Method id);
// The method's name; "unknown" for an id no entry has.
std::string_view MethodName(Method id);
// "auto, phong, …": the names, for messages.
std::string MethodNames();
// `--method`'s help: each name with its summary.
std::string MethodsHelp();
// `lumitree methods --json`: {"default": NAME, "methods": [{"name", "id", "summary",
// "capabilities": {...}}, ...]}, in table order.
nlohmann::json MethodsJson();
// Options that the method cannot honour (e.g. --quadtree-axis normal for raw), as one error.
Status CheckMethodOptions(const MethodEntry& method, const FitOptions& fit);

}  // namespace lumitree
