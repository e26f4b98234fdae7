#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "io/dataset.h"
#include "io/image_write.h"
#include "methods/model_reader.h"
#include "util/atomic_file.h"
#include "util/output_guard.h"
#include "util/progress.h"

namespace lumitree {

Result<std::vector<const DatasetFrame*>> SelectFrames(const Dataset& ds, const std::string& split,
                                                      const std::vector<int>& indices) {
  std::vector<const DatasetFrame*> out;
  if (!indices.empty()) {
    for (int i : indices) {
      if (i < 0 || i >= static_cast<int>(ds.frames.size())) {
        return Status::Error("--frame " + std::to_string(i) + ": transforms.json has " +
                             std::to_string(ds.frames.size()) + " frames");
      }
      out.push_back(&ds.frames[i]);
    }
    return out;
  }
  if (split == "all") {
    for (const auto& f : ds.frames) out.push_back(&f);
  } else if (split == "train" || split == "test") {
    out = ds.Split(split);
  } else {
    return Status::Error("--split: expected train, test or all (got " + split + ")");
  }
  if (out.empty()) return Status::Error(ds.root.string() + ": no frames in split " + split);
  return out;
}

Status RunRender(const RenderCommandOptions& o) {
  if (Status s = o.render.Check(); !s.ok()) return s;
  auto model = ReadModel(o.model);
  if (!model.ok()) return model.status();
  auto ds = LoadDataset(o.dataset);
  if (!ds.ok()) return ds.status();
  auto frames = SelectFrames(ds.value(), o.split, o.frames);
  if (!frames.ok()) return frames.status();
  std::vector<std::filesystem::path> input_paths = ds->Files();
  input_paths.push_back(o.model);
  const InputFiles inputs(input_paths);
  for (const DatasetFrame* f : frames.value()) {
    for (const char* ext : {".exr", ".png"}) {
      std::filesystem::path out = o.output / f->file_path;
      out.replace_extension(ext);
      if (Status s = CheckNotAnInput(out, inputs, "-o"); !s.ok()) return s;
    }
  }
  if (!o.timings_json.empty()) {
    if (Status s = CheckNotAnInput(o.timings_json, inputs, "--timings"); !s.ok()) return s;
  }
  using Clock = std::chrono::steady_clock;
  double render_s = 0.0, write_s = 0.0;
  nlohmann::json per_view = nlohmann::json::array();
  Progress progress("render: views", frames->size(), true);
  SurfelRenderer renderer(model.value(), o.render);
  for (const DatasetFrame* f : frames.value()) {
    const auto t0 = Clock::now();
    const RenderedView view = renderer.Render(f->camera);
    const auto t1 = Clock::now();
    const double view_s = std::chrono::duration<double>(t1 - t0).count();
    render_s += view_s;
    per_view.push_back({{"file_path", f->file_path}, {"render_s", view_s}});
    std::filesystem::path exr = o.output / f->file_path;
    exr.replace_extension(".exr");
    std::error_code ec;
    std::filesystem::create_directories(exr.parent_path(), ec);
    if (ec)
      return Status::Error(exr.parent_path().string() + ": cannot create folder: " + ec.message());
    if (Status s = WriteExr(exr, view.image); !s.ok()) return s;
    if (o.png) {
      std::filesystem::path png = exr;
      png.replace_extension(".png");
      if (Status s = WritePng(png, view.image); !s.ok()) return s;
    }
    write_s += std::chrono::duration<double>(Clock::now() - t1).count();
    progress.Advance();
  }
  if (!o.timings_json.empty()) {
    const double n = static_cast<double>(frames->size());
    nlohmann::json j = {{"views", frames->size()},
                        {"render_s", render_s},
                        {"write_s", write_s},
                        {"render_per_view_s", render_s / n},
                        {"views_render_s", per_view}};
    if (Status s = WriteFileAtomically(o.timings_json, j.dump(1) + "\n"); !s.ok()) return s;
  }
  return Status::Ok();
}

}  // namespace lumitree
