// The dataset of README.md, "Dataset": transforms.json plus one multilayer EXR per view.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/camera.h"
#include "util/status.h"

namespace lumitree {

inline constexpr int kDatasetFormatVersion = 1;

struct DatasetFrame {
  int index = 0;          // position in transforms.json's frames
  std::string file_path;  // as written, relative to the dataset folder
  std::string split;      // "train" or "test"
  std::string kind;       // "ring", "interpolation", "extrapolation" (may be empty)
  PinholeCamera camera;
};

// The effects the capture declares it simulated (`lumitree.effects.simulated`;
// blender_addon/README.md, "Capture"): which light paths Cycles traced, and whether the sensor
// clipped. Without the block nothing is declared, and reconstruction assumes any effect.
struct DatasetEffects {
  bool declared = false;
  std::vector<std::string> simulated;  // as written, in order

  bool Has(std::string_view effect) const {
    for (const auto& e : simulated) {
      if (e == effect) return true;
    }
    return false;
  }
};

// A shard of a capture (`lumitree.shard`, written by `render-dataset --shard I/N`): share
// `index` of `count`, 1-based, holding the views n < `views` with n % count == index - 1.
struct DatasetShard {
  int index = 1;
  int count = 1;
  int views = 0;
};

struct Dataset {
  std::filesystem::path root;
  std::vector<DatasetFrame> frames;
  double depth_background_sentinel = 1e10;  // depth at or above this is background
  double alpha_threshold = 0.5;             // alpha below this is background
  nlohmann::json lumitree;                  // the whole `lumitree` block, for reports
  DatasetEffects effects;
  std::optional<DatasetShard> shard;  // set for a shard, which may hold no train view
  uint64_t transforms_hash = 0;       // FNV-1a 64 of transforms.json's bytes

  std::vector<const DatasetFrame*> Split(const std::string& split) const;
  std::filesystem::path PathOf(const DatasetFrame& frame) const { return root / frame.file_path; }
  // transforms.json and every frame's EXR: what no command may write onto.
  std::vector<std::filesystem::path> Files() const;
};

// Reads and validates DATASET/transforms.json. Fails with "file: field: problem".
Result<Dataset> LoadDataset(const std::filesystem::path& root);
// The same from the file's text; `name` is the file named in messages.
Result<Dataset> ParseDataset(std::string_view text, const std::filesystem::path& root,
                             const std::string& name);

}  // namespace lumitree
