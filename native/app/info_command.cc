#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "appearance/global_appearance.h"
#include "appearance/model_file.h"
#include "io/dataset.h"
#include "methods/model_reader.h"
#include "methods/registry.h"
#include "scene/light_truth.h"

namespace lumitree {

namespace {

// The model's lights against the truth block of the dataset at `root` (scene/light_truth.h),
// seen from the centre of the model's leaves.
Result<nlohmann::json> LightsAgainstDataset(const Model& m, const std::filesystem::path& root) {
  auto ds = LoadDataset(root);
  if (!ds.ok()) return ds.status();
  auto truth = ReadTruthLights(ds->lumitree, (root / "transforms.json").string());
  if (!truth.ok()) return truth.status();
  std::vector<SceneLight> lights;
  if (const auto* g = dynamic_cast<const GlobalAppearance*>(m.appearance.get()))
    lights = g->lights();
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3f& p : m.position_m) box.extend(p.cast<double>());
  const Eigen::Vector3d centre =
      box.isEmpty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(box.center());
  return LightsAgainstTruth(truth.value(), lights, centre);
}

}  // namespace

Status RunInfo(const InfoOptions& o) {
  auto model = ReadModel(o.model);
  if (!model.ok()) return model.status();
  const Model& m = model.value();
  std::map<size_t, size_t> histogram;
  size_t lobes = 0;
  for (size_t i = 0; i < m.leaf_count(); ++i) {
    const size_t k = m.appearance->LobeCount(i);
    ++histogram[k];
    lobes += k;
  }
  nlohmann::json hist = nlohmann::json::object();
  for (const auto& [k, count] : histogram) hist[std::to_string(k)] = count;
  const size_t bytes = ModelFileBytes(m);
  const double leaves = static_cast<double>(std::max<size_t>(m.leaf_count(), 1));
  nlohmann::json j = {
      {"method", MethodName(m.method)},
      {"leaves", m.leaf_count()},
      {"samples", m.sample_count},
      {"voxel_m", m.voxel_m},
      {"quadtree_edge", m.quadtree_edge},
      {"background_estimator", BackgroundEstimatorName(m.background_estimator)},
      {"lobes_per_leaf_mean", static_cast<double>(lobes) / leaves},
      {"lobes_per_leaf_histogram", hist},
      {"bytes_total", bytes},
      {"bytes_per_leaf", static_cast<double>(bytes) / leaves},
      {"raw_bytes_total", m.raw_bytes},
      {"surfel_bytes_per_leaf", static_cast<double>(m.surfels.PayloadBytes()) / leaves},
      {"leaves_with_colour_term", m.surfels.colour_terms()},
      {"compression_vs_raw", static_cast<double>(m.raw_bytes) / static_cast<double>(bytes)},
      {"terms", m.terms.ToJson()},
  };
  m.appearance->DescribeInto(&j);
  if (!o.dataset.empty()) {
    auto against = LightsAgainstDataset(m, o.dataset);
    if (!against.ok()) return against.status();
    j["lights_against_truth"] = against.value();
  }
  std::printf("%s\n", j.dump(2).c_str());
  return Status::Ok();
}

}  // namespace lumitree
