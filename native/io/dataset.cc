#include "io/dataset.h"

#include <algorithm>
#include <cmath>

#include "io/json_fields.h"
#include "io/view_limits.h"
#include "util/checksum.h"
#include "util/read_file.h"

namespace lumitree {
namespace {

using nlohmann::json;

// The allowed ranges of native/README.md, "Inputs".
constexpr NumberRange kFocalPx{0.0, 1e7, /*lo_open=*/true};
constexpr NumberRange kPrincipalPointPx{-1e7, 1e7};
constexpr NumberRange kMatrixEntry{-1e7, 1e7};
constexpr NumberRange kAlphaThreshold{0.0, 1.0, /*lo_open=*/true};
constexpr NumberRange kDepthSentinelM{0.0, 1e30, /*lo_open=*/true};
constexpr int64_t kMaxShardViews = int64_t{1} << 24;

// lumitree.effects.simulated, when the capture wrote it: a list of effect names.
void ReadEffects(const json& lt, JsonFields& r, DatasetEffects* effects) {
  const json* block = r.Object(lt, "effects", "lumitree.effects", false);
  if (!block) return;
  const json* simulated = r.Array(*block, "simulated", "lumitree.effects.simulated", false);
  if (!simulated) return;
  effects->declared = true;
  for (size_t i = 0; i < simulated->size(); ++i) {
    const json& name = (*simulated)[i];
    if (!name.is_string()) {
      r.Fail("lumitree.effects.simulated[" + std::to_string(i) + "]", "expected a string");
      return;
    }
    effects->simulated.push_back(name.get<std::string>());
  }
}

// lumitree.shard, when the capture rendered one share of its views.
void ReadShard(const json& lt, JsonFields& r, Dataset* ds) {
  const json* block = r.Object(lt, "shard", "lumitree.shard", false);
  if (!block) return;
  DatasetShard s;
  s.views = int(r.Integer(*block, "views", "lumitree.shard.views", 1, kMaxShardViews));
  s.count = int(r.Integer(*block, "count", "lumitree.shard.count", 1, std::max(1, s.views)));
  s.index = int(r.Integer(*block, "index", "lumitree.shard.index", 1, std::max(1, s.count)));
  if (!r.failed()) ds->shard = s;
}

Status ReadHeader(const json& doc, JsonFields& r, Dataset* ds) {
  const json* lt = r.Object(doc, "lumitree", "lumitree", true);
  if (!lt) return Status::Error(r.status().message() + " (not a lumitree dataset)");
  ds->lumitree = *lt;
  const int64_t version =
      r.Integer(*lt, "format_version", "lumitree.format_version", 0, int64_t{1} << 31);
  if (r.failed()) return r.status();
  if (version != kDatasetFormatVersion) {
    r.Fail("lumitree.format_version", "unknown version " + std::to_string(version) +
                                          " (this build reads " +
                                          std::to_string(kDatasetFormatVersion) + ")");
    return r.status();
  }
  if (const json* depth = r.Object(*lt, "depth", "lumitree.depth", false)) {
    r.String(*depth, "semantics", "lumitree.depth.semantics", {"planar"}, "planar");
    ds->depth_background_sentinel = r.Number(
        *depth, "background_sentinel", "lumitree.depth.background_sentinel", kDepthSentinelM, 1e10);
  }
  ds->alpha_threshold =
      r.Number(*lt, "alpha_threshold", "lumitree.alpha_threshold", kAlphaThreshold, 0.5);
  ReadEffects(*lt, r, &ds->effects);
  ReadShard(*lt, r, ds);
  return r.failed() ? r.status() : Status::Ok();
}

// Intrinsics from `obj` (the document or one frame), each defaulting to `base`'s.
Status ReadIntrinsics(const json& obj, const std::string& prefix, const PinholeCamera* base,
                      JsonFields& r, PinholeCamera* cam) {
  auto opt = [&](auto v) { return base ? std::optional(v) : std::nullopt; };
  cam->width_px = int(r.Integer(obj, "w", prefix + "w", 1, kMaxViewSidePx,
                                opt(int64_t{base ? base->width_px : 0})));
  cam->height_px = int(r.Integer(obj, "h", prefix + "h", 1, kMaxViewSidePx,
                                 opt(int64_t{base ? base->height_px : 0})));
  if (r.failed()) return r.status();
  if (int64_t{cam->width_px} * cam->height_px > kMaxViewPixels) {
    r.Fail(prefix + "w", std::to_string(cam->width_px) + " x " + std::to_string(cam->height_px) +
                             " pixels: more than " + std::to_string(kMaxViewPixels) + " per view");
    return r.status();
  }
  cam->fl_x_px = r.Number(obj, "fl_x", prefix + "fl_x", kFocalPx, opt(base ? base->fl_x_px : 0));
  cam->fl_y_px =
      r.Number(obj, "fl_y", prefix + "fl_y", kFocalPx, base ? base->fl_y_px : cam->fl_x_px);
  cam->cx_px = r.Number(obj, "cx", prefix + "cx", kPrincipalPointPx,
                        base ? base->cx_px : cam->width_px / 2.0);
  cam->cy_px = r.Number(obj, "cy", prefix + "cy", kPrincipalPointPx,
                        base ? base->cy_px : cam->height_px / 2.0);
  return r.failed() ? r.status() : Status::Ok();
}

// Renders are written to OUTDIR / file_path: a path that is absolute or climbs out with ".."
// would write outside OUTDIR, or onto this dataset's own views.
Status ReadFilePath(const json& fr, const std::string& where, JsonFields& r, std::string* out) {
  *out = r.String(fr, "file_path", where + ".file_path", {});
  if (r.failed()) return r.status();
  const std::filesystem::path fp(*out);
  bool climbs = false;
  for (const auto& part : fp) climbs = climbs || part == "..";
  // A control character (NUL above all, where the operating system would cut the name short)
  // would make the file read or written differ from the one transforms.json names.
  const bool control =
      std::any_of(out->begin(), out->end(), [](char c) { return uint8_t(c) < 0x20; });
  if (control) {
    r.Fail(where + ".file_path", "contains a control character");
    return r.status();
  }
  if (out->empty() || fp.is_absolute() || fp.has_root_name() || climbs) {
    r.Fail(where + ".file_path",
           "expected a relative path inside the dataset without \"..\" (got \"" + *out + "\")");
    return r.status();
  }
  return Status::Ok();
}

// transform_matrix: camera-to-world, a rigid motion with the bottom row 0 0 0 1.
Status ReadPose(const json& fr, const std::string& where, JsonFields& r,
                Eigen::Isometry3d* world_from_cam) {
  const std::string field = where + ".transform_matrix";
  const json* m = r.Array(fr, "transform_matrix", field, true);
  if (m && m->size() != 4) r.Fail(field, "expected 4x4 numbers");
  if (r.failed()) return r.status();
  Eigen::Matrix4d mat;
  for (int row = 0; row < 4; ++row) {
    const json& rj = (*m)[row];
    if (!rj.is_array() || rj.size() != 4) {
      r.Fail(field, "expected 4x4 numbers");
      return r.status();
    }
    for (int col = 0; col < 4; ++col) {
      const std::string at = field + "[" + std::to_string(row) + "][" + std::to_string(col) + "]";
      // nlohmann parses NaN/Infinity only as non-numbers or null; both fail here.
      mat(row, col) = r.NumberValue(rj[col], at, kMatrixEntry);
    }
  }
  if (r.failed()) return r.status();
  if ((mat.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6) {
    r.Fail(field + "[3]", "expected the bottom row 0 0 0 1");
    return r.status();
  }
  if (!PoseFromMatrix(mat, world_from_cam)) {
    r.Fail(field, "rotation part is not orthonormal");
    return r.status();
  }
  return Status::Ok();
}

Result<DatasetFrame> ReadFrame(const json& fr, size_t i, const PinholeCamera& shared,
                               JsonFields& r) {
  const std::string where = "frames[" + std::to_string(i) + "]";
  if (!fr.is_object()) {
    r.Fail(where, "expected an object");
    return r.status();
  }
  DatasetFrame f;
  f.index = static_cast<int>(i);
  if (Status s = ReadFilePath(fr, where, r, &f.file_path); !s.ok()) return s;
  f.split = r.String(fr, "split", where + ".split", {"train", "test"}, "train");
  f.kind = r.String(fr, "kind", where + ".kind", {}, "");
  // Per-frame intrinsics override the shared ones where they differ (README.md, "Dataset").
  if (Status s = ReadIntrinsics(fr, where + ".", &shared, r, &f.camera); !s.ok()) return s;
  if (Status s = ReadPose(fr, where, r, &f.camera.world_from_cam); !s.ok()) return s;
  return f;
}

}  // namespace

std::vector<const DatasetFrame*> Dataset::Split(const std::string& split) const {
  std::vector<const DatasetFrame*> out;
  for (const auto& f : frames) {
    if (f.split == split) out.push_back(&f);
  }
  return out;
}

std::vector<std::filesystem::path> Dataset::Files() const {
  std::vector<std::filesystem::path> files = {root / "transforms.json"};
  for (const auto& f : frames) {
    std::filesystem::path p = PathOf(f);
    if (!p.has_extension()) p += ".exr";
    files.push_back(p);
  }
  return files;
}

Result<Dataset> ParseDataset(std::string_view text, const std::filesystem::path& root,
                             const std::string& name) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range (1e400).
    return Status::Error(name + ": not valid JSON (" + e.what() + ")");
  }
  JsonFields r(name);
  if (!doc.is_object()) return Status::Error(name + ": <root>: expected an object");
  Dataset ds;
  ds.root = root;
  ds.transforms_hash = Fnv1a64(text);
  if (Status s = ReadHeader(doc, r, &ds); !s.ok()) return s;
  PinholeCamera shared;
  if (Status s = ReadIntrinsics(doc, "", nullptr, r, &shared); !s.ok()) return s;
  const json* frames = r.Array(doc, "frames", "frames", true);
  if (frames && frames->empty()) r.Fail("frames", "expected a non-empty list");
  if (r.failed()) return r.status();
  for (size_t i = 0; i < frames->size(); ++i) {
    auto f = ReadFrame((*frames)[i], i, shared, r);
    if (!f.ok()) return f.status();
    ds.frames.push_back(std::move(f.value()));
  }
  if (!ds.shard && ds.Split("train").empty()) {
    return Status::Error(name + ": frames: no train views (no frame has split \"train\")");
  }
  return ds;
}

Result<Dataset> LoadDataset(const std::filesystem::path& root) {
  const std::filesystem::path file = root / "transforms.json";
  std::error_code ec;
  if (!std::filesystem::exists(root, ec)) return Status::Error(root.string() + ": no such dataset");
  auto text = ReadFileBytes(file);
  if (!text.ok()) return text.status();
  return ParseDataset(text.value(), root, file.string());
}

}  // namespace lumitree
