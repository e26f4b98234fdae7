// Fuzz target: the view reader on arbitrary file bytes, through OpenEXR. It must
// return a view or one error, never throw or crash; a view it accepts is finite where it must be.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_entry.h"
#include "io/exr_view.h"

namespace {

void ReadView(const uint8_t* data, size_t size) {
  // The reader reads files: each input goes to one scratch file per process, removed at exit.
  struct Scratch {
    std::filesystem::path path = std::filesystem::temp_directory_path() /
                                 ("lumitree_fuzz_exr_" + std::to_string(::getpid()) + ".exr");
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  };
  static const Scratch scratch;
  const std::filesystem::path& path = scratch.path;
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  lumitree::ViewReadOptions options;
  options.need_alpha = options.need_depth = options.want_glossy = true;
  options.need_normal = (size & 1) != 0;  // both with and without the Normal pass
  // As in every real read, transforms.json gives the size (the seeds' 8 x 8): a header that
  // claims another is refused before a buffer is sized.
  auto view = lumitree::ReadViewExr(path, options, 8, 8);
  if (!view.ok()) return;
  const size_t n = view->pixels();
  if (view->rgb.size() != 3 * n || view->alpha.size() != n || view->depth_m.size() != n) {
    std::abort();
  }
  for (float v : view->rgb) {
    if (!std::isfinite(v)) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return lumitree::fuzz::RunRefusingBadAlloc(&ReadView, data, size);
}
