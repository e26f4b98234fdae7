// OpenImageIO's service, from the module io/oiio_module.cc, loaded on the first call (and kept):
// commands that compute no Yee metric never load OpenImageIO.
#pragma once

#include <cstddef>
#include <filesystem>

#include "util/status.h"

namespace lumitree {

// The number of pixels of two linear RGB images (3 floats a pixel) that fail Yee's perceptual
// test (OpenImageIO's compare_Yee with its defaults).
Result<size_t> OiioYeeFailingPixels(int width, int height, const float* a_rgb, const float* b_rgb);

}  // namespace lumitree
