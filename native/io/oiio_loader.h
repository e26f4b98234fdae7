// OpenImageIO's services, from the module io/oiio_module.cc, loaded on the first call (and kept):
// commands that write no PNG and compute no Yee metric never load OpenImageIO.
#pragma once

#include <cstddef>
#include <filesystem>

#include "util/status.h"

namespace lumitree {

// Writes an 8-bit RGBA image (4 bytes a pixel, row-major from the top-left) to `path`, the format
// from its extension. Not atomic by itself (io/image_write.h is).
Status OiioWriteRgba8(const std::filesystem::path& path, int width, int height,
                      const unsigned char* rgba);

// The number of pixels of two linear RGB images (3 floats a pixel) that fail Yee's perceptual
// test (OpenImageIO's compare_Yee with its defaults).
Result<size_t> OiioYeeFailingPixels(int width, int height, const float* a_rgb, const float* b_rgb);

}  // namespace lumitree
