#include "io/ply_writer.h"

#include <bit>
#include <cstring>
#include <sstream>

#include "util/atomic_file.h"
#include "util/color.h"

namespace lumitree {

static_assert(std::endian::native == std::endian::little,
              "PLY writer assumes a little-endian host");

Status WritePly(const std::filesystem::path& path, const PlyPoints& points) {
  const size_t n = points.position.size();
  const size_t nf = points.float_names.size();
  if (points.background_rgb.size() != n || points.float_values.size() != n * nf) {
    return Status::Error(path.string() + ": internal error: PLY columns disagree in length");
  }
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\n";
  for (const auto& c : points.comments) header << "comment " << c << "\n";
  header << "element vertex " << n << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& name : points.float_names) header << "property float " << name << "\n";
  header << "end_header\n";
  std::string bytes = header.str();
  const size_t row = 3 * sizeof(float) + 3 + nf * sizeof(float);
  const size_t start = bytes.size();
  bytes.resize(start + n * row);
  char* out = bytes.data() + start;
  for (size_t i = 0; i < n; ++i) {
    std::memcpy(out, points.position[i].data(), 3 * sizeof(float));
    out += 3 * sizeof(float);
    for (int k = 0; k < 3; ++k) {
      *out++ = static_cast<char>(std::lround(LinearToSrgb(points.background_rgb[i][k]) * 255.0f));
    }
    std::memcpy(out, points.float_values.data() + i * nf, nf * sizeof(float));
    out += nf * sizeof(float);
  }
  return WriteFileAtomically(path, bytes);
}

}  // namespace lumitree
