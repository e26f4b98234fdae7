// Fuzz target: the model reader on arbitrary bytes. It must return a model or one error, never
// throw or crash. A model it accepts must shade every leaf to finite colours from any direction,
// export its PLY columns, and write back the very bytes it was read from.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "appearance/model_file.h"
#include "fuzz_entry.h"
#include "methods/model_reader.h"

namespace {

void DecodeAndUse(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto model = lumitree::DecodeModel(bytes, "fuzz.lumitree");
  if (!model.ok()) return;
  const lumitree::Model& m = model.value();
  // The poles, the azimuth seam and a generic direction (native/README.md, "Numerics").
  const Eigen::Vector3d dirs[] = {{0, 0, 1}, {0, 0, -1}, {-1, 0, 0}, {0.48, -0.6, 0.64}};
  std::vector<float> columns(m.appearance->PlyFloatNames().size());
  for (size_t leaf = 0; leaf < m.leaf_count() && leaf < 4096; ++leaf) {
    for (const auto& d : dirs) {
      const Eigen::Vector3f rgb = m.appearance->Radiance(leaf, m.background_rgb[leaf], d);
      if (!rgb.allFinite()) std::abort();
    }
    m.appearance->PlyFloats(leaf, columns.data());
    for (float v : columns) {
      if (!std::isfinite(v)) std::abort();
    }
  }
  auto again = lumitree::EncodeModel("fuzz.lumitree", m);
  if (!again.ok() || again.value() != bytes) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return lumitree::fuzz::RunRefusingBadAlloc(&DecodeAndUse, data, size);
}
