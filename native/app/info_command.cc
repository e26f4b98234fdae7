#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "appearance/model_file.h"
#include "methods/model_reader.h"
#include "methods/registry.h"

namespace lumitree {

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
  std::printf("%s\n", j.dump(2).c_str());
  return Status::Ok();
}

}  // namespace lumitree
