#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "appearance/global_appearance.h"
#include "appearance/model_file.h"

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
  };
  if (const auto* g = dynamic_cast<const GlobalAppearance*>(m.appearance.get())) {
    nlohmann::json lights = nlohmann::json::array();
    for (const SceneLight& l : g->lights()) {
      if (l.type == LightType::kPoint) {
        lights.push_back({{"type", "point"},
                          {"position", {l.position_m.x(), l.position_m.y(), l.position_m.z()}},
                          {"radius_m", l.radius_m}});
      } else {
        lights.push_back({{"type", "directional"},
                          {"direction", {l.direction.x(), l.direction.y(), l.direction.z()}},
                          {"angular_radius_rad", l.angular_radius_rad}});
      }
    }
    std::vector<size_t> members(g->materials().size(), 0);
    size_t global_leaves = 0;
    for (size_t i = 0; g->has_leaf_data() && i < m.leaf_count(); ++i) {
      if (g->material(i) != GlobalAppearance::kNoMaterial) ++members[g->material(i)];
      global_leaves += g->UsesGlobalLobes(i);
    }
    nlohmann::json materials = nlohmann::json::array();
    for (size_t k = 0; k < g->materials().size(); ++k) {
      const SceneMaterial& mat = g->materials()[k];
      materials.push_back(
          {{"index", k},
           {"leaves", members[k]},
           {"diffuse_rgb", {mat.diffuse_rgb.x(), mat.diffuse_rgb.y(), mat.diffuse_rgb.z()}},
           {"specular", mat.specular()},
           {"specular_rgb", {mat.specular_rgb.x(), mat.specular_rgb.y(), mat.specular_rgb.z()}},
           {"exponent", mat.exponent},
           {"shape", LobeShapeName(mat.shape)}});
    }
    j["lights"] = lights;
    j["materials"] = materials;
    j["leaves_with_global_lobes"] = global_leaves;
  }
  std::printf("%s\n", j.dump(2).c_str());
  return Status::Ok();
}

}  // namespace lumitree
