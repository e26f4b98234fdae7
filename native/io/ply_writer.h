// Binary little-endian PLY of the model's points: `x y z` (float, metres, world frame),
// `red green blue` (uchar, the background colour sRGB-encoded) and one float property per model
// parameter, named by the appearance model (documented in README.md, "Point export").
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "util/status.h"

namespace lumitree {

struct PlyPoints {
  std::vector<Eigen::Vector3f> position;
  std::vector<Eigen::Vector3f> background_rgb;  // linear; written as sRGB uchar
  std::vector<std::string> float_names;         // one per float column
  std::vector<float> float_values;              // row-major: point * float_names.size() + k
  std::vector<std::string> comments;            // header comments (units, method, version)
};

Status WritePly(const std::filesystem::path& path, const PlyPoints& points);

}  // namespace lumitree
