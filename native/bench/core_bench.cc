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

#include "appearance/model.h"
#include "fit/fit_model.h"
#include "io/dataset.h"
#include "io/exr_view.h"
#include "lightfield/light_field.h"
#include "render/surfel_renderer.h"
#include "util/allocator.h"
#include "util/parallel.h"
#include "util/progress.h"

using namespace lumitree;

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: lumitree_bench_core DATASET [REPEATS]\n");
    return 2;
  }
  TuneAllocatorForLargeBuffers();  // as lumitree itself does
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 5;
  Progress::SetEnabled(false);
  auto ds = LoadDataset(argv[1]);
  if (!ds.ok()) {
    std::fprintf(stderr, "lumitree_bench_core: error: %s\n", ds.message().c_str());
    return 1;
  }
  const auto train = ds->Split("train");
  LightFieldOptions lo;
  lo.progress = false;
  std::vector<double> decode_s, decode_needed_s, build_s, load_s, octree_s;
  size_t samples = 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    ParallelFor(train.size(), 0, [&](size_t v) { (void)DecodeExrOnly(ds->PathOf(*train[v])); });
    decode_s.push_back(Seconds(t0));
    t0 = std::chrono::steady_clock::now();
    ParallelFor(train.size(), 0,
                [&](size_t v) { (void)DecodeExrOnly(ds->PathOf(*train[v]), true); });
    decode_needed_s.push_back(Seconds(t0));
    t0 = std::chrono::steady_clock::now();
    LightFieldTimings timings;
    auto lf = BuildLightField(ds.value(), lo, &timings);
    build_s.push_back(Seconds(t0));
    load_s.push_back(timings.load_s);
    octree_s.push_back(timings.octree_s);
    if (!lf.ok()) {
      std::fprintf(stderr, "lumitree_bench_core: error: %s\n", lf.message().c_str());
      return 1;
    }
    samples = lf->samples.size();
  }
  auto lf = BuildLightField(ds.value(), lo);
  nlohmann::json out = {
      {"dataset", argv[1]},
      {"train_views", train.size()},
      {"samples", samples},
      {"threads", ResolveThreads(0)},
      {"decode_only_s", Median(decode_s)},
      {"decode_needed_channels_only_s", Median(decode_needed_s)},
      {"load_unproject_octree_s", Median(build_s)},
      {"load_unproject_s", Median(load_s)},
      {"octree_s", Median(octree_s)},
      {"ratio_to_decode_floor", Median(build_s) / Median(decode_s)},
      {"ratio_to_needed_channel_decode", Median(build_s) / Median(decode_needed_s)},
  };
  const auto test = ds->Split("test");
  for (Method method : {Method::kDiffuse, Method::kAuto, Method::kSh3, Method::kRaw}) {
    FitOptions fo;
    fo.method = method;
    fo.progress = false;
    auto model = FitModel(lf.value(), fo);
    std::vector<double> render_s;
    for (int r = 0; r < std::max(repeats, 5); ++r) {
      auto t0 = std::chrono::steady_clock::now();
      const RenderedView v = RenderView(model.value(), test.front()->camera, {});
      render_s.push_back(Seconds(t0));
      if (v.image.rgba.empty()) return 1;
    }
    out["render_view_s"][std::string(MethodName(method))] = Median(render_s);
  }
  out["render_view_file"] = test.front()->file_path;
  std::printf("%s\n", out.dump(1).c_str());
  return 0;
}
