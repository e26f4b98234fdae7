#include "io/exr_view.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <optional>
#include <string>

#include "io/view_limits.h"

namespace lumitree {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Index of the channel named `suffix` after a layer prefix (or exactly `flat`), if any.
std::optional<int> FindChannel(const OIIO::ImageSpec& spec, const std::string& suffix,
                               const std::string& flat) {
  for (int c = 0; c < spec.nchannels; ++c) {
    const std::string& name = spec.channelnames[c];
    if (EndsWith(name, "." + suffix) || name == suffix || name == flat) return c;
  }
  return std::nullopt;
}

std::string Where(const std::filesystem::path& path, const std::string& channel) {
  return path.string() + ": channel " + channel + ": ";
}

struct Decoded {
  OIIO::ImageSpec spec;
  int chbegin = 0;    // first channel decoded
  int nchannels = 0;  // channels decoded, interleaved per pixel
  std::vector<float> pixels;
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

// The smallest contiguous channel range holding every channel the view needs (in Blender's
// files, Combined and Depth come first, so Normal and Position are never decoded). Channels that
// are missing are left to ReadViewExr to report; with none found, everything is decoded.
std::pair<int, int> NeededRange(const OIIO::ImageSpec& spec, const ViewReadOptions& o) {
  int lo = spec.nchannels, hi = 0;
  for (const auto& [suffix, flat] : NeededChannels(o)) {
    if (auto c = FindChannel(spec, suffix, flat)) {
      lo = std::min(lo, *c);
      hi = std::max(hi, *c + 1);
    }
  }
  return lo < hi ? std::pair{lo, hi} : std::pair{0, spec.nchannels};
}

// Decodes channels [chbegin, chend) of the file, or all of them when chend < 0. `select`, if
// given, picks the range from the header before any pixel is read.
using ChannelSelect = std::pair<int, int> (*)(const OIIO::ImageSpec&, const ViewReadOptions&);

Result<Decoded> Decode(const std::filesystem::path& path, const ViewReadOptions* options = nullptr,
                       ChannelSelect select = nullptr, int expected_w = 0, int expected_h = 0) {
  if (!std::filesystem::exists(path)) return Status::Error(path.string() + ": missing file");
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) {
    return Status::Error(path.string() + ": cannot read image (" + OIIO::geterror() + ")");
  }
  Decoded d;
  d.spec = in->spec();
  // The header sizes the pixel buffer, so it is checked first (native/README.md, "Inputs").
  const OIIO::ImageSpec& spec = d.spec;
  if (spec.width <= 0 || spec.height <= 0 || spec.width > kMaxViewSidePx ||
      spec.height > kMaxViewSidePx || int64_t{spec.width} * spec.height > kMaxViewPixels) {
    return Status::Error(path.string() + ": image size " + std::to_string(spec.width) + "x" +
                         std::to_string(spec.height) + " outside the allowed [1, " +
                         std::to_string(kMaxViewSidePx) + "] per side and " +
                         std::to_string(kMaxViewPixels) + " pixels");
  }
  if (expected_w > 0 && (spec.width != expected_w || spec.height != expected_h)) {
    return Status::Error(path.string() + ": size " + std::to_string(spec.width) + "x" +
                         std::to_string(spec.height) + " disagrees with transforms.json (w, h = " +
                         std::to_string(expected_w) + "x" + std::to_string(expected_h) + ")");
  }
  if (spec.nchannels <= 0 || spec.nchannels > kMaxViewChannels) {
    return Status::Error(path.string() + ": " + std::to_string(spec.nchannels) +
                         " channels, outside [1, " + std::to_string(kMaxViewChannels) + "]");
  }
  auto [chbegin, chend] = select ? select(d.spec, *options) : std::pair{0, d.spec.nchannels};
  d.chbegin = chbegin;
  d.nchannels = chend - chbegin;
  d.pixels.resize(static_cast<size_t>(d.spec.width) * d.spec.height * d.nchannels);
  const bool ok = in->read_image(0, 0, chbegin, chend, OIIO::TypeDesc::FLOAT, d.pixels.data());
  std::string err = in->geterror();
  in->close();
  if (!ok) {
    return Status::Error(path.string() + ": corrupt or truncated image (" +
                         (err.empty() ? "read failed" : err) + ")");
  }
  return d;
}

}  // namespace

Result<size_t> DecodeExrOnly(const std::filesystem::path& path, bool needed_only) {
  const ViewReadOptions train_view;
  auto d = needed_only ? Decode(path, &train_view, &NeededRange) : Decode(path);
  if (!d.ok()) return d.status();
  return d->pixels.size();
}

namespace {

// Copies channels of a decoded view, checked, into the planes of a ViewImage.
class ChannelCopier {
 public:
  ChannelCopier(const std::filesystem::path& path, const Decoded& d) : path_(path), d_(d) {}
  size_t pixels() const { return static_cast<size_t>(d_.spec.width) * d_.spec.height; }
  std::optional<int> Find(const std::string& suffix, const std::string& flat) const {
    return FindChannel(d_.spec, suffix, flat);
  }
  // Copies `channel` into dst[p * stride + offset]. NaN fails, and so does Inf, except +Inf
  // where `allow_pos_inf` (depth: a ray that hit nothing).
  Status Copy(int channel, const std::string& label, std::vector<float>& dst, int stride,
              int offset, bool allow_pos_inf) const {
    const int width = d_.spec.width;
    const size_t n = pixels();
    for (size_t p = 0; p < n; ++p) {
      const float v = d_.pixels[p * d_.nchannels + (channel - d_.chbegin)];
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
  auto decoded = Decode(path, &options, &NeededRange, expected_w, expected_h);
  if (!decoded.ok()) return decoded.status();
  const ChannelCopier c(path, decoded.value());
  ViewImage view;
  view.width = decoded->spec.width;
  view.height = decoded->spec.height;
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
