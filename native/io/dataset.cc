#include "io/dataset.h"

#include <cmath>
#include <fstream>

namespace lumitree {
namespace {

using nlohmann::json;

// Pulls fields out of a JSON object, recording the first problem with its field path.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  bool failed() const { return !error_.empty(); }
  Status status() const { return Status::Error(file_ + ": " + error_); }

  void Fail(const std::string& field, const std::string& problem) {
    if (error_.empty()) error_ = field + ": " + problem;
  }

  double Number(const json& obj, const std::string& key, const std::string& field,
                std::optional<double> fallback = std::nullopt) {
    if (!obj.contains(key)) {
      if (fallback) return *fallback;
      Fail(field, "missing");
      return 0.0;
    }
    const json& v = obj[key];
    if (!v.is_number()) {
      Fail(field, "expected a number");
      return 0.0;
    }
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(field, "not finite");
    return d;
  }

 private:
  std::string file_;
  std::string error_;
};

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

Result<Dataset> LoadDataset(const std::filesystem::path& root) {
  const std::filesystem::path file = root / "transforms.json";
  const std::string name = file.string();
  std::ifstream in(file);
  if (!in) {
    if (!std::filesystem::exists(root)) return Status::Error(root.string() + ": no such dataset");
    return Status::Error(name + ": cannot open (missing file?)");
  }
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    return Status::Error(name + ": not valid JSON (" + e.what() + ")");
  }
  if (!doc.is_object()) return Status::Error(name + ": <root>: expected an object");
  Reader r(name);
  Dataset ds;
  ds.root = root;

  if (!doc.contains("lumitree") || !doc["lumitree"].is_object()) {
    return Status::Error(name + ": lumitree: missing (not a lumitree dataset)");
  }
  ds.lumitree = doc["lumitree"];
  const json& lt = ds.lumitree;
  if (!lt.contains("format_version") || !lt["format_version"].is_number_integer()) {
    return Status::Error(name + ": lumitree.format_version: missing");
  }
  if (lt["format_version"].get<int>() != kDatasetFormatVersion) {
    return Status::Error(name + ": lumitree.format_version: unknown version " +
                         lt["format_version"].dump() + " (this build reads " +
                         std::to_string(kDatasetFormatVersion) + ")");
  }
  if (lt.contains("depth") && lt["depth"].is_object()) {
    const json& depth = lt["depth"];
    if (depth.contains("semantics") && depth["semantics"] != "planar") {
      return Status::Error(name + ": lumitree.depth.semantics: only \"planar\" is supported");
    }
    ds.depth_background_sentinel =
        r.Number(depth, "background_sentinel", "lumitree.depth.background_sentinel", 1e10);
  }
  ds.alpha_threshold = r.Number(lt, "alpha_threshold", "lumitree.alpha_threshold", 0.5);

  const json w = doc.value("w", json()), h = doc.value("h", json());
  if (!w.is_number_integer() || w.get<int>() <= 0)
    return Status::Error(name + ": w: expected a positive integer");
  if (!h.is_number_integer() || h.get<int>() <= 0)
    return Status::Error(name + ": h: expected a positive integer");
  PinholeCamera shared;
  shared.width_px = w.get<int>();
  shared.height_px = h.get<int>();
  shared.fl_x_px = r.Number(doc, "fl_x", "fl_x");
  shared.fl_y_px = r.Number(doc, "fl_y", "fl_y", shared.fl_x_px);
  shared.cx_px = r.Number(doc, "cx", "cx", shared.width_px / 2.0);
  shared.cy_px = r.Number(doc, "cy", "cy", shared.height_px / 2.0);
  if (r.failed()) return r.status();
  if (!(shared.fl_x_px > 0 && shared.fl_y_px > 0))
    return Status::Error(name + ": fl_x: must be positive");

  if (!doc.contains("frames") || !doc["frames"].is_array() || doc["frames"].empty()) {
    return Status::Error(name + ": frames: expected a non-empty list");
  }
  const json& frames = doc["frames"];
  for (size_t i = 0; i < frames.size(); ++i) {
    const std::string where = "frames[" + std::to_string(i) + "]";
    const json& fr = frames[i];
    if (!fr.is_object()) return Status::Error(name + ": " + where + ": expected an object");
    DatasetFrame f;
    f.index = static_cast<int>(i);
    if (!fr.contains("file_path") || !fr["file_path"].is_string()) {
      return Status::Error(name + ": " + where + ".file_path: missing");
    }
    f.file_path = fr["file_path"].get<std::string>();
    // Renders are written to OUTDIR / file_path: a path that is absolute or climbs out with ".."
    // would write outside OUTDIR, or onto this dataset's own views.
    const std::filesystem::path fp(f.file_path);
    bool climbs = false;
    for (const auto& part : fp) climbs = climbs || part == "..";
    if (f.file_path.empty() || fp.is_absolute() || fp.has_root_name() || climbs) {
      return Status::Error(name + ": " + where +
                           ".file_path: expected a relative path inside the "
                           "dataset without \"..\" (got \"" +
                           f.file_path + "\")");
    }
    f.split = fr.value("split", std::string("train"));
    if (f.split != "train" && f.split != "test") {
      return Status::Error(name + ": " + where + ".split: expected \"train\" or \"test\"");
    }
    f.kind = fr.value("kind", std::string());
    f.camera = shared;
    // Per-frame intrinsics override the shared ones where they differ (README.md, "Dataset").
    if (fr.contains("w")) f.camera.width_px = static_cast<int>(r.Number(fr, "w", where + ".w"));
    if (fr.contains("h")) f.camera.height_px = static_cast<int>(r.Number(fr, "h", where + ".h"));
    f.camera.fl_x_px = r.Number(fr, "fl_x", where + ".fl_x", shared.fl_x_px);
    f.camera.fl_y_px = r.Number(fr, "fl_y", where + ".fl_y", shared.fl_y_px);
    f.camera.cx_px = r.Number(fr, "cx", where + ".cx", shared.cx_px);
    f.camera.cy_px = r.Number(fr, "cy", where + ".cy", shared.cy_px);
    const json& m = fr.value("transform_matrix", json());
    if (!m.is_array() || m.size() != 4) {
      return Status::Error(name + ": " + where + ".transform_matrix: expected 4x4 numbers");
    }
    Eigen::Matrix4d mat;
    for (int row = 0; row < 4; ++row) {
      if (!m[row].is_array() || m[row].size() != 4) {
        return Status::Error(name + ": " + where + ".transform_matrix: expected 4x4 numbers");
      }
      for (int col = 0; col < 4; ++col) {
        const json& v = m[row][col];
        // nlohmann parses NaN/Infinity only as non-numbers or null; both land here.
        if (!v.is_number() || !std::isfinite(v.get<double>())) {
          return Status::Error(name + ": " + where + ".transform_matrix[" + std::to_string(row) +
                               "][" + std::to_string(col) + "]: not a finite number");
        }
        mat(row, col) = v.get<double>();
      }
    }
    if (!PoseFromMatrix(mat, &f.camera.world_from_cam)) {
      return Status::Error(name + ": " + where +
                           ".transform_matrix: rotation part is not orthonormal");
    }
    if (r.failed()) return r.status();
    ds.frames.push_back(std::move(f));
  }
  if (ds.Split("train").empty()) {
    return Status::Error(name + ": frames: no train views (no frame has split \"train\")");
  }
  return ds;
}

}  // namespace lumitree
