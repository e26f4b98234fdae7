// One rendered view read from its multilayer EXR. Channels are found by suffix (README.md,
// "Dataset"): "Combined.R/G/B/A", "Depth.Z", optionally "GlossDir.R/G/B" and "GlossInd.R/G/B"; the
// layer prefix ("ViewLayer.", "View Layer.") is ignored, and a flat file with R, G, B, A, Z also
// works.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "util/status.h"

namespace lumitree {

struct ViewImage {
  int width = 0;
  int height = 0;
  std::vector<float> rgb;      // linear radiance, 3 per pixel, row-major from the top-left
  std::vector<float> alpha;    // empty when not requested
  std::vector<float> depth_m;  // planar depth; empty when not requested
  std::vector<float> glossy;   // GlossDir + GlossInd, 3 per pixel; empty when absent/not requested
  std::vector<float> normal;   // Normal pass, 3 per pixel, world frame; empty when not requested

  size_t pixels() const { return static_cast<size_t>(width) * height; }
  Eigen::Vector3f Rgb(size_t p) const { return {rgb[3 * p], rgb[3 * p + 1], rgb[3 * p + 2]}; }
};

struct ViewReadOptions {
  bool need_alpha = true;
  bool need_depth = true;
  bool want_glossy = false;  // read the glossy passes when present
  bool need_normal = false;  // read the Normal pass (world frame), for checking estimated normals
};

// Reads and checks a view: the channels exist, the size matches (when expected_w/h > 0), and
// colour, alpha and depth hold no NaN (and colour/alpha no Inf; +Inf depth means background).
Result<ViewImage> ReadViewExr(const std::filesystem::path& path, const ViewReadOptions& options,
                              int expected_w = 0, int expected_h = 0);

// Decodes an EXR and nothing more: the floor that loading is measured against. Every channel, or
// with `needed_only` just the channel range ReadViewExr decodes for a train view.
Result<size_t> DecodeExrOnly(const std::filesystem::path& path, bool needed_only = false);

}  // namespace lumitree
