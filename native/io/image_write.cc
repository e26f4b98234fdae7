#include "io/image_write.h"

#include <OpenImageIO/imageio.h>

#include "util/atomic_file.h"
#include "util/color.h"

namespace lumitree {
namespace {

Status Write(const std::filesystem::path& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc type,
             const void* data) {
  AtomicFile file(path);
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out)
    return Status::Error(path.string() + ": cannot create writer (" + OIIO::geterror() + ")");
  if (!out->open(file.temp_path().string(), spec)) {
    return Status::Error(path.string() + ": cannot write (" + out->geterror() + ")");
  }
  const bool ok = out->write_image(type, data);
  const bool closed = out->close();
  if (!ok || !closed)
    return Status::Error(path.string() + ": write failed (" + out->geterror() + ")");
  return file.Commit();
}

}  // namespace

Status WriteExr(const std::filesystem::path& path, const RgbaImage& image) {
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", "zip");
  spec.attribute("oiio:ColorSpace", "Linear");
  return Write(path, spec, OIIO::TypeDesc::FLOAT, image.rgba.data());
}

Status WritePng(const std::filesystem::path& path, const RgbaImage& image) {
  std::vector<unsigned char> bytes(image.rgba.size());
  for (size_t i = 0; i < image.rgba.size(); ++i) {
    const float v =
        (i % 4 == 3) ? std::clamp(image.rgba[i], 0.0f, 1.0f) : LinearToSrgb(image.rgba[i]);
    bytes[i] = static_cast<unsigned char>(std::lround(v * 255.0f));
  }
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
  return Write(path, spec, OIIO::TypeDesc::UINT8, bytes.data());
}

Result<RgbaImage> ReadRgba(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) return Status::Error(path.string() + ": cannot read image (" + OIIO::geterror() + ")");
  const OIIO::ImageSpec& spec = in->spec();
  RgbaImage img;
  img.width = spec.width;
  img.height = spec.height;
  img.rgba.assign(static_cast<size_t>(spec.width) * spec.height * 4, 1.0f);
  const int channels = std::min(spec.nchannels, 4);
  const bool ok =
      in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, img.rgba.data(), 4 * sizeof(float));
  in->close();
  if (!ok) return Status::Error(path.string() + ": corrupt or truncated image");
  return img;
}

}  // namespace lumitree
