// The part of lumitree that uses OpenImageIO: Yee's perceptual metric. It is a
// module that io/oiio_loader.h loads on first use, not a library the program links, because
// Debian's OpenImageIO brings a few hundred libraries with it, whose loading and start-up every
// command would otherwise pay (native/README.md, "Libraries"). A plain C interface, so the
// module shares no C++ types with the program.
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <string>

namespace {

void SetError(const std::string& message, char* error, size_t error_size) {
  if (error_size > 0) std::snprintf(error, error_size, "%s", message.c_str());
}

}  // namespace

extern "C" {

// The number of pixels of two linear RGB images (3 floats a pixel) that fail Yee's test, with
// OpenImageIO's defaults; -1 with the reason in `error` if the comparison fails.
__attribute__((visibility("default"))) long lumitree_oiio_yee_failing_pixels(
    int width, int height, const float* a_rgb, const float* b_rgb, char* error, size_t error_size) {
  const OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::FLOAT);
  const OIIO::ImageBuf a(spec, const_cast<float*>(a_rgb));
  const OIIO::ImageBuf b(spec, const_cast<float*>(b_rgb));
  OIIO::ImageBufAlgo::CompareResults result{};
  const int fails = OIIO::ImageBufAlgo::compare_Yee(a, b, result);
  if (fails < 0) {
    SetError(OIIO::geterror(), error, error_size);
    return -1;
  }
  return fails;
}

}  // extern "C"
