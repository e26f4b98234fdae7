// End-to-end timings of the reconstruction core on a real dataset, each measured side by side
// with its reference in the same process, alternating so drift hits both alike:
//   (a) load + unproject + octree  vs  merely decoding the same train EXRs (same threads);
//   (b) rendering one test view from the model (diffuse and raw).
// Prints JSON. Used by tools/bench-core, which adds Cycles' time and peak memory.
//   lumitree_bench_core DATASET [REPEATS]
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "appearance/model.h"
#include "fit/fit_model.h"
#include "io/dataset.h"
#include "io/exr_view.h"
#include "lightfield/light_field.h"
#include "methods/registry.h"
#include "render/surfel_renderer.h"
#include "util/allocator.h"
#include "util/parallel.h"
#include "util/progress.h"
#include "util/seconds.h"

using namespace lumitree;

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

namespace {

// Medians over `repeats` runs: decoding every channel, decoding only the needed ones, and the
// whole load-unproject-octree stage with its two parts.
Status TimeLoading(const Dataset& ds, int repeats, nlohmann::json* out) {
  const auto train = ds.Split("train");
  LightFieldOptions lo;
  lo.progress = false;
  std::vector<double> decode_s, decode_needed_s, build_s, load_s, octree_s;
  size_t samples = 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    ParallelFor(train.size(), 0, [&](size_t v) { (void)DecodeExrOnly(ds.PathOf(*train[v])); });
    decode_s.push_back(SecondsSince(t0));
    t0 = std::chrono::steady_clock::now();
    ParallelFor(train.size(), 0,
                [&](size_t v) { (void)DecodeExrOnly(ds.PathOf(*train[v]), true); });
    decode_needed_s.push_back(SecondsSince(t0));
    t0 = std::chrono::steady_clock::now();
    LightFieldTimings timings;
    auto lf = BuildLightField(ds, lo, &timings);
    build_s.push_back(SecondsSince(t0));
    load_s.push_back(timings.load_s);
    octree_s.push_back(timings.octree_s);
    if (!lf.ok()) return lf.status();
    samples = lf->samples.size();
  }
  (*out)["train_views"] = train.size();
  (*out)["samples"] = samples;
  (*out)["threads"] = ResolveThreads(0);
  (*out)["decode_only_s"] = Median(decode_s);
  (*out)["decode_needed_channels_only_s"] = Median(decode_needed_s);
  (*out)["load_unproject_octree_s"] = Median(build_s);
  (*out)["load_unproject_s"] = Median(load_s);
  (*out)["octree_s"] = Median(octree_s);
  (*out)["ratio_to_decode_floor"] = Median(build_s) / Median(decode_s);
  (*out)["ratio_to_needed_channel_decode"] = Median(build_s) / Median(decode_needed_s);
  return Status::Ok();
}

// Only the decoding of every train view's EXR (all channels), in parallel: the floor that
// tools/bench-scale sets reconstruction beside.
nlohmann::json TimeDecoding(const Dataset& ds, int repeats) {
  const auto train = ds.Split("train");
  std::vector<double> decode_s;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    ParallelFor(train.size(), 0, [&](size_t v) { (void)DecodeExrOnly(ds.PathOf(*train[v])); });
    decode_s.push_back(SecondsSince(t0));
  }
  return {{"decode_only_s", Median(decode_s)}, {"train_views", train.size()}};
}

// The median time to render the first test view, for a few methods.
Status TimeRendering(const Dataset& ds, int repeats, nlohmann::json* out) {
  LightFieldOptions lo;
  lo.progress = false;
  auto lf = BuildLightField(ds, lo);
  if (!lf.ok()) return lf.status();
  const auto test = ds.Split("test");
  if (test.empty()) return Status::Error("the dataset has no test view to render");
  for (std::string_view name : {"diffuse", "auto", "sh3", "raw"}) {
    const MethodEntry* method = FindMethod(name);
    FitOptions fo;
    fo.method = method->id;
    fo.progress = false;
    GlobalFitOptions go;
    MethodFitReport report;
    auto model = method->fit(lf.value(), fo, go, &report);
    if (!model.ok()) return model.status();
    std::vector<double> render_s;
    SurfelRenderer renderer(model.value(), {});
    for (int r = 0; r < std::max(repeats, 5); ++r) {
      auto t0 = std::chrono::steady_clock::now();
      const RenderedView v = renderer.Render(test.front()->camera);
      render_s.push_back(SecondsSince(t0));
      if (v.image.rgba.empty()) return Status::Error("empty render");
    }
    (*out)["render_view_s"][std::string(name)] = Median(render_s);
  }
  (*out)["render_view_file"] = test.front()->file_path;
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: lumitree_bench_core DATASET [REPEATS] [--decode-only]\n");
    return 2;
  }
  RestartWithHugePages(argv);      // as lumitree itself does
  TuneAllocatorForLargeBuffers();  // likewise
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 5;
  Progress::SetEnabled(false);
  auto ds = LoadDataset(argv[1]);
  if (ds.ok() && argc > 3 && std::string_view(argv[3]) == "--decode-only") {
    std::printf("%s\n", TimeDecoding(ds.value(), repeats).dump().c_str());
    return 0;
  }
  nlohmann::json out = {{"dataset", argv[1]}};
  Status s = ds.ok() ? TimeLoading(ds.value(), repeats, &out) : ds.status();
  if (s.ok()) s = TimeRendering(ds.value(), repeats, &out);
  if (!s.ok()) {
    std::fprintf(stderr, "lumitree_bench_core: error: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("%s\n", out.dump(1).c_str());
  return 0;
}
