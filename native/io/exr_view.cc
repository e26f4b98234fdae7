#include "io/exr_view.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include <cmath>
#include <exception>
#include <optional>
#include <string>

#include "io/view_limits.h"
#include "util/check.h"

namespace lumitree {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Index of the channel named `suffix` after a layer prefix (or exactly `flat`), if any.
std::optional<int> FindChannel(const std::vector<std::string>& names, const std::string& suffix,
                               const std::string& flat) {
  for (int c = 0; c < static_cast<int>(names.size()); ++c) {
    const std::string& name = names[c];
    if (EndsWith(name, "." + suffix) || name == suffix || name == flat) return c;
  }
  return std::nullopt;
}

std::string Where(const std::filesystem::path& path, const std::string& channel) {
  return path.string() + ": channel " + channel + ": ";
}

// A view's header and the channels decoded from it, one float plane each (row-major from the
// data window's top-left); channels not asked for have an empty plane.
struct Decoded {
  int width = 0, height = 0;
  std::vector<std::string> names;  // every channel of the file, in the file's order
  std::vector<std::vector<float>> plane;
};

// The channels a view read needs, as (suffix, flat name) pairs for FindChannel.
std::vector<std::pair<std::string, std::string>> NeededChannels(const ViewReadOptions& o) {
  std::vector<std::pair<std::string, std::string>> out = {
      {"Combined.R", "R"}, {"Combined.G", "G"}, {"Combined.B", "B"}};
  if (o.need_alpha) out.emplace_back("Combined.A", "A");
  if (o.need_depth) out.emplace_back("Depth.Z", "Z");
  if (o.want_glossy) {
    for (const char* pass : {"GlossDir", "GlossInd"}) {
      for (const char* c : {"R", "G", "B"}) out.emplace_back(std::string(pass) + "." + c, "");
    }
  }
  if (o.need_normal) {
    for (const char* c : {"X", "Y", "Z"}) out.emplace_back(std::string("Normal.") + c, "");
  }
  return out;
}

// Which channels to decode: those the view needs (the missing ones are left to ReadViewExr to
// report), or, without options, every channel.
std::vector<bool> ChannelsToDecode(const std::vector<std::string>& names,
                                   const ViewReadOptions* options) {
  std::vector<bool> wanted(names.size(), options == nullptr);
  if (options) {
    for (const auto& [suffix, flat] : NeededChannels(*options)) {
      if (auto c = FindChannel(names, suffix, flat)) wanted[*c] = true;
    }
  }
  return wanted;
}

// The header's size and channel count against the limits (native/README.md, "Inputs") and the
// dataset, before any pixel buffer is sized.
Status CheckHeader(const std::filesystem::path& path, int64_t width, int64_t height,
                   size_t channels, int expected_w, int expected_h) {
  if (Status s = CheckViewSize(path, width, height); !s.ok()) return s;
  if (expected_w > 0 && (width != expected_w || height != expected_h)) {
    return Status::Error(path.string() + ": size " + std::to_string(width) + "x" +
                         std::to_string(height) + " disagrees with transforms.json (w, h = " +
                         std::to_string(expected_w) + "x" + std::to_string(expected_h) + ")");
  }
  if (channels == 0 || channels > static_cast<size_t>(kMaxViewChannels)) {
    return Status::Error(path.string() + ": " + std::to_string(channels) +
                         " channels, outside [1, " + std::to_string(kMaxViewChannels) + "]");
  }
  return Status::Ok();
}

// Decodes the channels the view needs (every channel without `options`) as floats, with
// OpenEXR itself: its exceptions become one error line naming the file.
Result<Decoded> Decode(const std::filesystem::path& path, const ViewReadOptions* options = nullptr,
                       int expected_w = 0, int expected_h = 0) {
  if (!std::filesystem::exists(path)) return Status::Error(path.string() + ": missing file");
  std::optional<Imf::InputFile> file;
  try {
    file.emplace(path.c_str(), 0);  // on this thread: the callers decode views in parallel
  } catch (const std::exception& e) {
    return Status::Error(path.string() + ": cannot read image (" + e.what() + ")");
  }
  Decoded d;
  const Imath::Box2i window = file->header().dataWindow();
  const int64_t w = int64_t{window.max.x} - window.min.x + 1;
  const int64_t h = int64_t{window.max.y} - window.min.y + 1;
  const Imf::ChannelList& channels = file->header().channels();
  for (auto c = channels.begin(); c != channels.end(); ++c) d.names.emplace_back(c.name());
  if (Status s = CheckHeader(path, w, h, d.names.size(), expected_w, expected_h); !s.ok()) {
    return s;
  }
  d.width = static_cast<int>(w);
  d.height = static_cast<int>(h);
  const std::vector<bool> wanted = ChannelsToDecode(d.names, options);
  d.plane.resize(d.names.size());
  const size_t pixels = static_cast<size_t>(d.width) * d.height;
  Imf::FrameBuffer frame;
  for (size_t c = 0; c < d.names.size(); ++c) {
    if (!wanted[c]) continue;
    d.plane[c].assign(pixels, 0.0f);
    // OpenEXR addresses pixel (x, y) of the data window at base + x * xStride + y * yStride.
    char* base = reinterpret_cast<char*>(d.plane[c].data()) -
                 (int64_t{window.min.x} + int64_t{window.min.y} * d.width) *
                     static_cast<int64_t>(sizeof(float));
    frame.insert(d.names[c], Imf::Slice(Imf::FLOAT, base, sizeof(float),
                                        sizeof(float) * static_cast<size_t>(d.width)));
  }
  try {
    file->setFrameBuffer(frame);
    file->readPixels(window.min.y, window.max.y);
  } catch (const std::exception& e) {
    return Status::Error(path.string() + ": corrupt or truncated image (" + e.what() + ")");
  }
  return d;
}

}  // namespace

Result<size_t> DecodeExrOnly(const std::filesystem::path& path, bool needed_only) {
  const ViewReadOptions train_view;
  auto d = Decode(path, needed_only ? &train_view : nullptr);
  if (!d.ok()) return d.status();
  size_t values = 0;
  for (const std::vector<float>& p : d->plane) values += p.size();
  return values;
}

namespace {

// Copies channels of a decoded view, checked, into the planes of a ViewImage.
class ChannelCopier {
 public:
  ChannelCopier(const std::filesystem::path& path, const Decoded& d) : path_(path), d_(d) {}
  size_t pixels() const { return static_cast<size_t>(d_.width) * d_.height; }
  std::optional<int> Find(const std::string& suffix, const std::string& flat) const {
    return FindChannel(d_.names, suffix, flat);
  }
  // Copies `channel` into dst[p * stride + offset]. NaN fails, and so does Inf, except +Inf
  // where `allow_pos_inf` (depth: a ray that hit nothing).
  Status Copy(int channel, const std::string& label, std::vector<float>& dst, int stride,
              int offset, bool allow_pos_inf) const {
    const int width = d_.width;
    const size_t n = pixels();
    const std::vector<float>& plane = d_.plane[channel];
    LUMITREE_CHECK(plane.size() == n);  // ChannelsToDecode decoded every channel found
    for (size_t p = 0; p < n; ++p) {
      const float v = plane[p];
      if (std::isnan(v) || (std::isinf(v) && !(allow_pos_inf && v > 0))) {
        return Status::Error(Where(path_, label) + (std::isnan(v) ? "NaN" : "Inf") + " at pixel (" +
                             std::to_string(p % width) + ", " + std::to_string(p / width) + ")");
      }
      dst[p * stride + offset] = v;
    }
    return Status::Ok();
  }
  // The same for the channel named `suffix` (or `flat`), which must exist.
  Status CopyRequired(const std::string& suffix, const std::string& flat, std::vector<float>& dst,
                      int stride, int offset, bool allow_pos_inf) const {
    auto c = Find(suffix, flat);
    if (!c) return Status::Error(Where(path_, suffix) + "missing");
    return Copy(*c, suffix, dst, stride, offset, allow_pos_inf);
  }

 private:
  const std::filesystem::path& path_;
  const Decoded& d_;
};

// GlossDir + GlossInd, where the file has either; left empty where it has neither.
Status ReadGlossy(const ChannelCopier& c, std::vector<float>* glossy_out) {
  const size_t n = c.pixels();
  std::vector<float> glossy(3 * n, 0.0f), part(3 * n);
  bool any = false;
  for (const char* pass : {"GlossDir", "GlossInd"}) {
    for (int k = 0; k < 3; ++k) {
      const std::string name = std::string(pass) + "." + "RGB"[k];
      auto channel = c.Find(name, "");
      if (!channel) continue;
      any = true;
      if (Status s = c.Copy(*channel, name, part, 3, k, false); !s.ok()) return s;
    }
    for (size_t i = 0; i < 3 * n && any; ++i) glossy[i] += part[i];
    std::fill(part.begin(), part.end(), 0.0f);
  }
  if (any) *glossy_out = std::move(glossy);
  return Status::Ok();
}

}  // namespace

Result<ViewImage> ReadViewExr(const std::filesystem::path& path, const ViewReadOptions& options,
                              int expected_w, int expected_h) {
  // The size is checked against transforms.json before any pixel buffer is sized.
  auto decoded = Decode(path, &options, expected_w, expected_h);
  if (!decoded.ok()) return decoded.status();
  const ChannelCopier c(path, decoded.value());
  ViewImage view;
  view.width = decoded->width;
  view.height = decoded->height;
  const size_t n = view.pixels();
  view.rgb.resize(3 * n);
  for (int k = 0; k < 3; ++k) {
    const std::string flat(1, "RGB"[k]);
    if (Status s = c.CopyRequired("Combined." + flat, flat, view.rgb, 3, k, false); !s.ok())
      return s;
  }
  if (options.need_alpha) {
    view.alpha.resize(n);
    if (Status s = c.CopyRequired("Combined.A", "A", view.alpha, 1, 0, false); !s.ok()) return s;
  }
  if (options.need_depth) {
    view.depth_m.resize(n);
    if (Status s = c.CopyRequired("Depth.Z", "Z", view.depth_m, 1, 0, true); !s.ok()) return s;
  }
  if (options.want_glossy) {
    if (Status s = ReadGlossy(c, &view.glossy); !s.ok()) return s;
  }
  if (options.need_normal) {
    view.normal.resize(3 * n);
    for (int k = 0; k < 3; ++k) {
      const std::string name = std::string("Normal.") + "XYZ"[k];
      if (Status s = c.CopyRequired(name, "", view.normal, 3, k, false); !s.ok()) return s;
    }
  }
  return view;
}

}  // namespace lumitree
