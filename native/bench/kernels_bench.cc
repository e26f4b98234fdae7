// Google Benchmark for the per-sample and per-leaf kernels. The end-to-end goals (load vs decode,
// render vs Cycles, memory per sample) are measured by tools/bench-core on a real dataset.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "appearance/background.h"
#include "fit/phong_fit.h"
#include "geometry/direction_map.h"
#include "lightfield/direction_quadtree.h"
#include "lightfield/octree.h"
#include "scene/shadow_rays.h"

namespace lumitree {
namespace {

std::vector<LightFieldSample> RandomSamples(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g;
  std::vector<LightFieldSample> s;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f dir = Eigen::Vector3f(g(rng), g(rng), std::abs(g(rng))).normalized();
    s.emplace_back(
        Eigen::Vector3f(0.5f, 0.4f, 0.3f) + 0.01f * Eigen::Vector3f(g(rng), g(rng), g(rng)), dir,
        0);
  }
  return s;
}

void BM_DirectionToDisk(benchmark::State& state) {
  const auto samples = RandomSamples(1024, 1);
  const DirectionFrame frame;
  for (auto _ : state) {
    for (const auto& s : samples)
      benchmark::DoNotOptimize(frame.ToDisk(s.dir_to_camera().cast<double>()));
  }
  state.SetItemsProcessed(state.iterations() * samples.size());
}
BENCHMARK(BM_DirectionToDisk);

void BM_MortonKey(benchmark::State& state) {
  const OctreeGrid grid(Eigen::Vector3d::Zero(), 0.01, 12);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 40.0);
  std::vector<Eigen::Vector3d> pts(1024);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  for (auto _ : state) {
    for (const auto& p : pts) benchmark::DoNotOptimize(grid.KeyOf(p));
  }
  state.SetItemsProcessed(state.iterations() * pts.size());
}
BENCHMARK(BM_MortonKey);

// One leaf of ~50 samples: its quadtree and background colour (the diffuse fit per leaf).
void BM_DiffuseLeafFit(benchmark::State& state) {
  const auto samples = RandomSamples(static_cast<size_t>(state.range(0)), 3);
  const DirectionFrame frame;
  const auto estimator = static_cast<BackgroundEstimator>(state.range(1));
  std::vector<Eigen::Vector3f> colours;
  for (auto _ : state) {
    const auto q = DirectionQuadtree::Build(samples, frame, 64);
    colours.clear();
    for (const auto& e : q.elements()) colours.push_back(e.rgb);
    benchmark::DoNotOptimize(EstimateBackground(colours, estimator));
  }
}
BENCHMARK(BM_DiffuseLeafFit)->Args({50, 0})->Args({50, 1})->Args({500, 1});

// A one-lobe leaf with ~50 observations, as the goal states it: 12 of them on a n = 30
// highlight (within about its half-width, 0.21 rad) and the rest on the background.
LeafObservations OneLobeLeaf(int count) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  PhongLobe lobe;
  lobe.centre_dir = Eigen::Vector3f(0.2f, 0.1f, 1.0f).normalized();
  lobe.rgb = Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  lobe.exponent = 30.0f;
  LeafObservations leaf;
  leaf.element_size = 2.0 / 64;
  const DirectionFrame frame;
  for (int k = 0; k < count; ++k) {
    Observation o;
    const double spread = k < 12 ? 0.15 : 1.5;
    o.dir =
        (lobe.centre_dir.cast<double>() + spread * Eigen::Vector3d(g(rng), g(rng), 0.3 * g(rng)))
            .normalized();
    o.disk = frame.ToDisk(o.dir);
    o.rgb = Eigen::Vector3d(0.2, 0.15, 0.1) + lobe.Radiance(o.dir).cast<double>() +
            0.003 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    leaf.obs.push_back(o);
  }
  PrepareObservations(leaf, BackgroundEstimator::kMedianMad);
  return leaf;
}

void BM_PhongLeafFit(benchmark::State& state) {
  const LeafObservations leaf = OneLobeLeaf(static_cast<int>(state.range(0)));
  PhongFitOptions options;
  options.select_by_bic = true;
  options.max_iterations = static_cast<int>(state.range(1));
  size_t lobes = 0;
  for (auto _ : state) {
    const PhongFitResult r = FitPhongLeaf(leaf, options, nullptr);
    lobes = r.lobes.size();
    benchmark::DoNotOptimize(r.background);
  }
  state.counters["lobes"] = static_cast<double>(lobes);
}
BENCHMARK(BM_PhongLeafFit)
    ->Args({50, 50})
    ->Args({50, 10})
    ->Args({50, 5})
    ->Unit(benchmark::kMicrosecond);

// A flat leaf: what auto pays for a diffuse leaf (the cheap skip).
void BM_AutoFlatLeaf(benchmark::State& state) {
  LeafObservations leaf = OneLobeLeaf(50);
  for (auto& o : leaf.obs) o.rgb = Eigen::Vector3d(0.2, 0.15, 0.1);
  PrepareObservations(leaf, BackgroundEstimator::kMedianMad);
  PhongFitOptions options;
  options.select_by_bic = true;
  for (auto _ : state) benchmark::DoNotOptimize(FitPhongLeaf(leaf, options, nullptr).background);
}
BENCHMARK(BM_AutoFlatLeaf)->Unit(benchmark::kMicrosecond);

// Shadow rays from a floor of 256 x 256 leaves towards a point light above, past a sphere of
// leaves that shadows part of it (scene/shadow_rays.h): what the shadow, shading and penumbra
// stages trace. range(0): the grid's levels (9: the dense block table; 11: the searched one).
void BM_ShadowRays(benchmark::State& state) {
  const int levels = static_cast<int>(state.range(0));
  const double voxel = 0.02;
  const OctreeGrid grid(Eigen::Vector3d(-3.0, -3.0, -0.5), voxel, levels);
  std::vector<uint64_t> keys;
  const auto add = [&](const Eigen::Vector3d& p) { keys.push_back(*grid.KeyOf(p)); };
  for (int i = 0; i < 256; ++i) {
    for (int j = 0; j < 256; ++j) add({-2.56 + i * voxel, -2.56 + j * voxel, 0.0});
  }
  std::mt19937 rng(4);
  std::normal_distribution<double> g;
  for (int k = 0; k < 40000; ++k) {
    add(Eigen::Vector3d(0.0, 0.0, 0.6) +
        0.5 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  const Octree octree(grid, keys);
  std::vector<Eigen::Vector3f> position;
  for (uint64_t k : keys) position.push_back(grid.CellCentre(k).cast<float>());
  const ShadowRays rays(octree, position, 1.5, 0.5);
  const Eigen::Vector3d light(1.5, -1.0, 3.5);
  size_t blocked = 0, traced = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < position.size(); i += 7) {
      const Eigen::Vector3d start = rays.StartOf(i, Eigen::Vector3d::UnitZ());
      const Eigen::Vector3d d = light - start;
      blocked += rays.Blocked(i, start, d.normalized(), d.norm());
      ++traced;
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(traced));
  state.counters["blocked_share"] = static_cast<double>(blocked) / static_cast<double>(traced);
}
BENCHMARK(BM_ShadowRays)->Arg(9)->Arg(11)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lumitree

BENCHMARK_MAIN();
