// `lumitree normals`: the leaf normals (lightfield/leaf_normals.h) checked against the dataset's
// Normal pass. Each leaf's true normal is the mean of the Normal pass over the train pixels that
// land in it; a leaf whose true normals spread by more than kEdgeSpreadDeg is an edge leaf (it
// straddles a crease or a silhouette), reported apart from the smooth ones. Smooth leaves are
// split again into flat and curved ones (a face neighbour's true normal differs by more than
// kCurvedDeg), so that a large plane (a floor) does not hide the error on curved surfaces.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "io/exr_view.h"
#include "lightfield/leaf_normals.h"
#include "lightfield/light_field.h"
#include "util/atomic_file.h"
#include "util/output_guard.h"
#include "util/progress.h"

namespace lumitree {
namespace {

constexpr double kEdgeSpreadDeg = 5.0;
constexpr double kCurvedDeg = 0.5;

nlohmann::json Stats(std::vector<double> deg) {
  if (deg.empty()) return {{"leaves", 0}};
  std::sort(deg.begin(), deg.end());
  auto q = [&](double f) { return deg[static_cast<size_t>(f * (deg.size() - 1))]; };
  return {{"leaves", deg.size()}, {"median_deg", q(0.5)}, {"p90_deg", q(0.9)}, {"max_deg", q(1.0)}};
}

}  // namespace

Status RunNormals(const NormalsOptions& o) {
  auto ds = LoadDataset(o.dataset);
  if (!ds.ok()) return ds.status();
  if (!o.json.empty()) {
    if (Status s = CheckNotAnInput(o.json, ds->Files(), "--json"); !s.ok()) return s;
  }
  LightFieldOptions lfo;
  lfo.threads = o.threads;
  auto lf = BuildLightField(ds.value(), lfo);
  if (!lf.ok()) return lf.status();
  NormalOptions no;
  no.threads = o.threads;
  no.radius_cells = o.radius_cells;
  const LeafNormals est = EstimateLeafNormals(lf.value(), no);

  const size_t leaves = lf->leaf_count();
  std::vector<Eigen::Vector3d> truth_sum(leaves, Eigen::Vector3d::Zero());
  std::vector<uint32_t> truth_count(leaves, 0);
  const auto train = ds->Split("train");
  Progress progress("normals: Normal pass", train.size(), true);
  for (const DatasetFrame* f : train) {
    ViewReadOptions ro;
    ro.need_normal = true;
    auto view = ReadViewExr(ds->PathOf(*f), ro, f->camera.width_px, f->camera.height_px);
    if (!view.ok()) return view.status();
    for (int j = 0; j < view->height; ++j) {
      for (int i = 0; i < view->width; ++i) {
        const size_t p = static_cast<size_t>(j) * view->width + i;
        if (!IsSurfacePixel(view->alpha[p], view->depth_m[p], ds.value())) continue;
        auto leaf = lf->octree.FindLeaf(f->camera.UnprojectPixel(i, j, view->depth_m[p]));
        if (!leaf) continue;
        const Eigen::Vector3d n(view->normal[3 * p], view->normal[3 * p + 1],
                                view->normal[3 * p + 2]);
        if (n.norm() < 0.5) continue;  // no normal written at this pixel
        truth_sum[*leaf] += n.normalized();
        ++truth_count[*leaf];
      }
    }
    progress.Advance();
  }
  std::vector<double> smooth, flat, curved, edge, all;
  const double edge_cos = std::cos(kEdgeSpreadDeg * M_PI / 180.0);
  const double curved_cos = std::cos(kCurvedDeg * M_PI / 180.0);
  for (size_t l = 0; l < leaves; ++l) {
    if (truth_count[l] == 0) continue;
    const double resultant = truth_sum[l].norm() / truth_count[l];  // 1: every normal agrees
    const Eigen::Vector3d t = truth_sum[l].normalized();
    const double c = std::clamp(t.dot(est.normal[l].cast<double>()), -1.0, 1.0);
    const double deg = std::acos(c) * 180.0 / M_PI;
    all.push_back(deg);
    if (resultant < edge_cos) {
      edge.push_back(deg);
      continue;
    }
    smooth.push_back(deg);
    bool is_curved = false;
    lf->octree.ForEachNeighbour(l, 1, [&](size_t j, const Eigen::Vector3i& offset) {
      const bool face = offset.cwiseAbs().sum() == 1;
      if (face && truth_count[j] > 0 && truth_sum[j].normalized().dot(t) < curved_cos)
        is_curved = true;
    });
    (is_curved ? curved : flat).push_back(deg);
  }
  nlohmann::json out = {{"leaves", leaves},
                        {"fallbacks", est.fallbacks},
                        {"radius_cells", no.radius_cells},
                        {"edge_spread_deg", kEdgeSpreadDeg},
                        {"all", Stats(all)},
                        {"curved_deg", kCurvedDeg},
                        {"smooth", Stats(smooth)},
                        {"smooth_flat", Stats(flat)},
                        {"smooth_curved", Stats(curved)},
                        {"edge", Stats(edge)}};
  std::printf("%s\n", out.dump(2).c_str());
  if (!o.json.empty()) return WriteFileAtomically(o.json, out.dump(2) + "\n");
  return Status::Ok();
}

}  // namespace lumitree
