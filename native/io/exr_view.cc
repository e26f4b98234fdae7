#include "io/exr_view.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <optional>
#include <string>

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
                       ChannelSelect select = nullptr) {
  if (!std::filesystem::exists(path)) return Status::Error(path.string() + ": missing file");
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) {
    return Status::Error(path.string() + ": cannot read image (" + OIIO::geterror() + ")");
  }
  Decoded d;
  d.spec = in->spec();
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

Result<ViewImage> ReadViewExr(const std::filesystem::path& path, const ViewReadOptions& options,
                              int expected_w, int expected_h) {
  auto decoded = Decode(path, &options, &NeededRange);
  if (!decoded.ok()) return decoded.status();
  const OIIO::ImageSpec& spec = decoded->spec;
  const std::vector<float>& px = decoded->pixels;
  const int first = decoded->chbegin;
  if (expected_w > 0 && (spec.width != expected_w || spec.height != expected_h)) {
    return Status::Error(path.string() + ": size " + std::to_string(spec.width) + "x" +
                         std::to_string(spec.height) + " disagrees with transforms.json (w, h = " +
                         std::to_string(expected_w) + "x" + std::to_string(expected_h) + ")");
  }
  ViewImage view;
  view.width = spec.width;
  view.height = spec.height;
  const size_t n = view.pixels();
  const int nch = decoded->nchannels;

  auto need = [&](const std::string& suffix, const std::string& flat) -> Result<int> {
    auto c = FindChannel(spec, suffix, flat);
    if (!c) return Status::Error(Where(path, suffix) + "missing");
    return *c;
  };
  // Copies one channel into dst[k * stride + offset], checking values.
  auto copy = [&](int channel, const std::string& label, std::vector<float>& dst, int stride,
                  int offset, bool allow_pos_inf) -> Status {
    for (size_t p = 0; p < n; ++p) {
      const float v = px[p * nch + (channel - first)];
      if (std::isnan(v) || (std::isinf(v) && !(allow_pos_inf && v > 0))) {
        return Status::Error(Where(path, label) + (std::isnan(v) ? "NaN" : "Inf") + " at pixel (" +
                             std::to_string(p % view.width) + ", " +
                             std::to_string(p / view.width) + ")");
      }
      dst[p * stride + offset] = v;
    }
    return Status::Ok();
  };

  view.rgb.resize(3 * n);
  const char* rgb_names[3] = {"R", "G", "B"};
  for (int k = 0; k < 3; ++k) {
    auto c = need(std::string("Combined.") + rgb_names[k], rgb_names[k]);
    if (!c.ok()) return c.status();
    if (Status s = copy(c.value(), std::string("Combined.") + rgb_names[k], view.rgb, 3, k, false);
        !s.ok()) {
      return s;
    }
  }
  if (options.need_alpha) {
    auto c = need("Combined.A", "A");
    if (!c.ok()) return c.status();
    view.alpha.resize(n);
    if (Status s = copy(c.value(), "Combined.A", view.alpha, 1, 0, false); !s.ok()) return s;
  }
  if (options.need_depth) {
    auto c = need("Depth.Z", "Z");
    if (!c.ok()) return c.status();
    view.depth_m.resize(n);
    if (Status s = copy(c.value(), "Depth.Z", view.depth_m, 1, 0, true); !s.ok()) return s;
  }
  if (options.want_glossy) {
    std::vector<float> glossy(3 * n, 0.0f), part(3 * n);
    bool any = false;
    for (const char* pass : {"GlossDir", "GlossInd"}) {
      for (int k = 0; k < 3; ++k) {
        auto c = FindChannel(spec, std::string(pass) + "." + rgb_names[k], "");
        if (!c) continue;
        any = true;
        if (Status s = copy(*c, std::string(pass) + "." + rgb_names[k], part, 3, k, false);
            !s.ok()) {
          return s;
        }
      }
      for (size_t i = 0; i < 3 * n && any; ++i) glossy[i] += part[i];
      std::fill(part.begin(), part.end(), 0.0f);
    }
    if (any) view.glossy = std::move(glossy);
  }
  if (options.need_normal) {
    view.normal.resize(3 * n);
    for (int k = 0; k < 3; ++k) {
      const std::string name = std::string("Normal.") + "XYZ"[k];
      auto c = need(name, "");
      if (!c.ok()) return c.status();
      if (Status s = copy(c.value(), name, view.normal, 3, k, false); !s.ok()) return s;
    }
  }
  return view;
}

}  // namespace lumitree
