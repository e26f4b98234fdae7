#include "io/image_write.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfThreading.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <optional>
#include <thread>

#include "io/view_limits.h"
#include "util/atomic_file.h"
#include "util/color.h"

namespace lumitree {
namespace {

constexpr const char* kRgba[4] = {"R", "G", "B", "A"};

// One interleaved RGBA float buffer as four OpenEXR slices, with (0, 0) at the window's corner.
Imf::FrameBuffer RgbaSlices(float* rgba, const Imath::Box2i& window, int width,
                            const std::vector<bool>& present) {
  Imf::FrameBuffer frame;
  const int64_t origin = int64_t{window.min.x} + int64_t{window.min.y} * width;
  for (int c = 0; c < 4; ++c) {
    if (!present[c]) continue;
    char* base =
        reinterpret_cast<char*>(rgba + c) - origin * static_cast<int64_t>(4 * sizeof(float));
    frame.insert(kRgba[c], Imf::Slice(Imf::FLOAT, base, 4 * sizeof(float),
                                      4 * sizeof(float) * static_cast<size_t>(width)));
  }
  return frame;
}

// The threads a written EXR compresses its line blocks on: every core, as a view is written
// while nothing else runs (OpenEXR's global pool, sized once; ReadRgba below and
// io/exr_view.cc pass 0 threads and do not use it).
int WriterThreads() {
  static const int threads = [] {
    const int n = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    Imf::setGlobalThreadCount(n);
    return n;
  }();
  return threads;
}

}  // namespace

Status WriteExr(const std::filesystem::path& path, const RgbaImage& image) {
  AtomicFile file(path);
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const char* c : kRgba) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    Imf::OutputFile out(file.temp_path().c_str(), header, WriterThreads());
    const Imath::Box2i window = header.dataWindow();
    out.setFrameBuffer(RgbaSlices(const_cast<float*>(image.rgba.data()), window, image.width,
                                  std::vector<bool>(4, true)));
    out.writePixels(image.height);
  } catch (const std::exception& e) {
    return Status::Error(path.string() + ": write failed (" + e.what() + ")");
  }
  return file.Commit();
}

Status WritePng(const std::filesystem::path& path, const RgbaImage& image) {
  std::vector<unsigned char> bytes(image.rgba.size());
  for (size_t i = 0; i < image.rgba.size(); ++i) {
    const float v =
        (i % 4 == 3) ? std::clamp(image.rgba[i], 0.0f, 1.0f) : LinearToSrgb(image.rgba[i]);
    bytes[i] = static_cast<unsigned char>(std::lround(v * 255.0f));
  }
  AtomicFile file(path);
  // libpng's simplified writer: 8-bit RGBA, marked as sRGB.
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGBA;
  if (!png_image_write_to_file(&png, file.temp_path().c_str(), 0, bytes.data(), 0, nullptr)) {
    const std::string why = png.message;
    png_image_free(&png);
    return Status::Error(path.string() + ": write failed (" + why + ")");
  }
  return file.Commit();
}

Result<RgbaImage> ReadRgba(const std::filesystem::path& path) {
  std::optional<Imf::InputFile> in;
  try {
    in.emplace(path.c_str(), 0);  // on this thread: the callers read images in parallel
  } catch (const std::exception& e) {
    return Status::Error(path.string() + ": cannot read image (" + e.what() + ")");
  }
  const Imath::Box2i window = in->header().dataWindow();
  const int64_t w = int64_t{window.max.x} - window.min.x + 1;
  const int64_t h = int64_t{window.max.y} - window.min.y + 1;
  if (Status s = CheckViewSize(path, w, h); !s.ok()) return s;
  std::vector<bool> present(4);
  for (int c = 0; c < 4; ++c) present[c] = in->header().channels().findChannel(kRgba[c]);
  if (!present[0] || !present[1] || !present[2]) {
    return Status::Error(path.string() + ": not an RGB image (channels R, G and B expected)");
  }
  RgbaImage img;
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  img.rgba.assign(static_cast<size_t>(w) * h * 4, 1.0f);  // alpha 1 where the file has none
  try {
    in->setFrameBuffer(RgbaSlices(img.rgba.data(), window, img.width, present));
    in->readPixels(window.min.y, window.max.y);
  } catch (const std::exception& e) {
    return Status::Error(path.string() + ": corrupt or truncated image (" + e.what() + ")");
  }
  return img;
}

}  // namespace lumitree
