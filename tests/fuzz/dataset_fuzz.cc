// Fuzz target: the dataset loader on arbitrary transforms.json text. It must return a dataset or
// one error, never throw or crash, and a dataset it accepts must hold cameras that project.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "fuzz_entry.h"
#include "io/dataset.h"

namespace {

void ParseAndUse(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto ds = lumitree::ParseDataset(text, "/fuzz", "/fuzz/transforms.json");
  if (!ds.ok()) return;
  for (const auto& f : ds->frames) {
    const lumitree::PinholeCamera& cam = f.camera;
    if (cam.width_px <= 0 || cam.height_px <= 0 || !(cam.fl_x_px > 0) || !(cam.fl_y_px > 0)) {
      std::abort();  // the loader let an impossible camera through
    }
    const Eigen::Vector3d centre = cam.CentreInWorld();
    if (!centre.allFinite()) std::abort();
  }
  (void)ds->Files();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return lumitree::fuzz::RunRefusingBadAlloc(&ParseAndUse, data, size);
}
