#include "io/oiio_loader.h"

#include <dlfcn.h>

#include <string>
#include <system_error>

namespace lumitree {
namespace {

using YeeFailingPixels = long (*)(int, int, const float*, const float*, char*, size_t);

struct Module {
  Status status = Status::Ok();
  YeeFailingPixels yee_failing_pixels = nullptr;
};

// Beside the program's folder (bin/../lib, as the build lays it out), else where the build put
// it.
std::filesystem::path ModulePath() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path beside =
        exe.parent_path().parent_path() / "lib" / LUMITREE_OIIO_MODULE_NAME;
    if (std::filesystem::exists(beside, ec)) return beside;
  }
  return LUMITREE_OIIO_MODULE_PATH;
}

Module Load() {
  Module m;
  const std::filesystem::path path = ModulePath();
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = ::dlerror();
    m.status = Status::Error(path.string() + ": cannot load the OpenImageIO module (" +
                             (why ? why : "unknown") + "); rebuild with tools/setup");
    return m;
  }
  m.yee_failing_pixels =
      reinterpret_cast<YeeFailingPixels>(::dlsym(handle, "lumitree_oiio_yee_failing_pixels"));
  if (!m.yee_failing_pixels) {
    m.status = Status::Error(path.string() + ": not lumitree's OpenImageIO module");
  }
  return m;
}

const Module& TheModule() {
  static const Module module = Load();
  return module;
}

}  // namespace

Result<size_t> OiioYeeFailingPixels(int width, int height, const float* a_rgb, const float* b_rgb) {
  const Module& m = TheModule();
  if (!m.status.ok()) return m.status;
  char error[512] = "";
  const long fails = m.yee_failing_pixels(width, height, a_rgb, b_rgb, error, sizeof error);
  if (fails < 0) return Status::Error(std::string("Yee comparison failed: ") + error);
  return static_cast<size_t>(fails);
}

}  // namespace lumitree
