#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/commands.h"
#include "io/dataset.h"
#include "io/exr_view.h"
#include "io/image_write.h"
#include "metrics/image_metrics.h"
#include "util/atomic_file.h"
#include "util/output_guard.h"

namespace lumitree {
namespace {

nlohmann::json MetricsJson(const ViewMetrics& m) {
  return {{"psnr", m.psnr_db},
          {"ssim", m.ssim},
          {"highlight_psnr",
           m.highlight_psnr_db ? nlohmann::json(*m.highlight_psnr_db) : nlohmann::json()},
          {"yee_fail_fraction", m.yee_fail_fraction}};
}

// Mean of each metric over the views that have it (highlight PSNR is unset without highlights).
nlohmann::json MeanJson(const std::vector<ViewMetrics>& views) {
  double psnr = 0, ssim = 0, yee = 0, hl = 0;
  size_t n_hl = 0;
  for (const auto& m : views) {
    psnr += m.psnr_db;
    ssim += m.ssim;
    yee += m.yee_fail_fraction;
    if (m.highlight_psnr_db) {
      hl += *m.highlight_psnr_db;
      ++n_hl;
    }
  }
  const double n = static_cast<double>(std::max<size_t>(views.size(), 1));
  return {{"psnr", psnr / n},
          {"ssim", ssim / n},
          {"highlight_psnr", n_hl ? nlohmann::json(hl / n_hl) : nlohmann::json()},
          {"yee_fail_fraction", yee / n},
          {"views", views.size()}};
}

}  // namespace

namespace {

std::filesystem::path RenderOf(const CompareOptions& o, const DatasetFrame& f) {
  std::filesystem::path path = o.renders / f.file_path;
  path.replace_extension(".exr");
  return path;
}

// --json is neither one of the dataset's files nor one of the renders compared.
Status CheckJsonOutput(const CompareOptions& o, const Dataset& ds,
                       const std::vector<const DatasetFrame*>& frames) {
  if (o.json.empty()) return Status::Ok();
  std::vector<std::filesystem::path> inputs = ds.Files();
  for (const DatasetFrame* f : frames) inputs.push_back(RenderOf(o, *f));
  return CheckNotAnInput(o.json, inputs, "--json");
}

// One view's metrics: the truth (with its glossy passes, for the highlight mask) against the
// render of the same camera.
Result<ViewMetrics> CompareView(const CompareOptions& o, const Dataset& ds, const DatasetFrame& f) {
  ViewReadOptions ro;
  ro.need_depth = false;
  ro.want_glossy = true;
  auto truth = ReadViewExr(ds.PathOf(f), ro, f.camera.width_px, f.camera.height_px);
  if (!truth.ok()) return truth.status();
  const std::filesystem::path path = RenderOf(o, f);
  if (!std::filesystem::exists(path)) {
    return Status::Error(path.string() + ": missing render (run lumitree render first)");
  }
  auto render = ReadRgba(path);
  if (!render.ok()) return render.status();
  ImageView t{truth->width, truth->height, truth->rgb, truth->alpha};
  ImageView r{render->width, render->height, {}, {}};
  const size_t n = static_cast<size_t>(r.width) * r.height;
  r.rgb.resize(3 * n);
  r.alpha.resize(n);
  for (size_t p = 0; p < n; ++p) {
    for (int c = 0; c < 3; ++c) r.rgb[3 * p + c] = render->rgba[4 * p + c];
    r.alpha[p] = render->rgba[4 * p + 3];
  }
  auto m = CompareImages(t, r, truth->glossy);
  if (!m.ok()) return Status::Error(path.string() + ": " + m.message());
  return m;
}

std::string Shown(std::optional<double> db) {
  return db ? std::to_string(*db).substr(0, 6) : "n/a";
}

void PrintRow(const std::string& view, const std::string& kind, double psnr, double ssim,
              std::optional<double> highlight_psnr, double yee) {
  std::printf("%-16s %-14s %8.2f %6.3f %8s %9.4f\n", view.c_str(), kind.c_str(), psnr, ssim,
              Shown(highlight_psnr).c_str(), yee);
}

}  // namespace

Status RunCompare(const CompareOptions& o) {
  auto ds = LoadDataset(o.dataset);
  if (!ds.ok()) return ds.status();
  auto frames = SelectFrames(ds.value(), o.split, {});
  if (!frames.ok()) return frames.status();
  if (Status s = CheckJsonOutput(o, ds.value(), frames.value()); !s.ok()) return s;
  nlohmann::json views = nlohmann::json::array();
  std::vector<ViewMetrics> all;
  std::map<std::string, std::vector<ViewMetrics>> by_kind;
  std::printf("%-16s %-14s %8s %6s %8s %9s\n", "view", "kind", "PSNR dB", "SSIM", "hl PSNR",
              "Yee fail");
  for (const DatasetFrame* f : frames.value()) {
    auto m = CompareView(o, ds.value(), *f);
    if (!m.ok()) return m.status();
    nlohmann::json v = MetricsJson(m.value());
    v["file"] = f->file_path;
    v["kind"] = f->kind;
    v["covered_pixels"] = m->covered_pixels;
    v["highlight_pixels"] = m->highlight_pixels;
    views.push_back(v);
    all.push_back(m.value());
    by_kind[f->kind.empty() ? "unknown" : f->kind].push_back(m.value());
    PrintRow(f->file_path, f->kind, m->psnr_db, m->ssim, m->highlight_psnr_db,
             m->yee_fail_fraction);
  }
  nlohmann::json mean = MeanJson(all);
  PrintRow("mean", "", mean["psnr"].get<double>(), mean["ssim"].get<double>(),
           mean["highlight_psnr"].is_null()
               ? std::nullopt
               : std::optional<double>(mean["highlight_psnr"].get<double>()),
           mean["yee_fail_fraction"].get<double>());
  if (o.json.empty()) return Status::Ok();
  nlohmann::json doc = {{"views", views}, {"mean", mean}, {"split", o.split}};
  for (const auto& [kind, list] : by_kind) doc["mean_by_kind"][kind] = MeanJson(list);
  doc["highlight_mask"] = {{"glossy_share_min", kHighlightShare}};
  return WriteFileAtomically(o.json, doc.dump(1) + "\n");
}

}  // namespace lumitree
