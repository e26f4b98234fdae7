#include "scene/materials.h"

#include <algorithm>
#include <map>
#include <numeric>

namespace lumitree {
namespace {

struct UnionFind {
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  size_t Find(size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void Join(size_t a, size_t b) {
    a = Find(a), b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // deterministic roots
  }
  std::vector<size_t> parent;
};

double Brightness(const Eigen::Vector3f& c) { return (c.x() + c.y() + c.z()) / 3.0; }

}  // namespace

MaterialClusters ClusterMaterials(const Octree& octree, std::span<const Eigen::Vector3f> rgb,
                                  const MaterialOptions& o) {
  const size_t n = octree.leaf_count();
  UnionFind uf(n);
  std::vector<bool> usable(n);
  for (size_t i = 0; i < n; ++i)
    usable[i] = rgb[i].allFinite() && Brightness(rgb[i]) >= o.min_brightness;
  auto agree = [&](size_t a, size_t b) {
    const double ba = Brightness(rgb[a]), bb = Brightness(rgb[b]);
    if (std::max(ba, bb) > o.max_brightness_ratio * std::min(ba, bb)) return false;
    const Eigen::Vector3f ca = rgb[a] / (3.0f * static_cast<float>(ba));
    const Eigen::Vector3f cb = rgb[b] / (3.0f * static_cast<float>(bb));
    return (ca - cb).cwiseAbs().sum() <= o.max_chroma_l1;
  };
  for (size_t i = 0; i < n; ++i) {
    if (!usable[i]) continue;
    octree.ForEachNeighbour(i, 1, [&](size_t j, const Eigen::Vector3i&) {
      if (j > i && usable[j] && agree(i, j)) uf.Join(i, j);
    });
  }
  std::map<size_t, std::vector<size_t>> groups;
  for (size_t i = 0; i < n; ++i) {
    if (usable[i]) groups[uf.Find(i)].push_back(i);
  }
  MaterialClusters out;
  out.leaf_material.assign(n, kNoMaterialIndex);
  for (const auto& [root, members] : groups) {  // ordered by root: deterministic indices
    if (members.size() < o.min_leaves || out.mean_rgb.size() + 1 >= kNoMaterialIndex) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (size_t i : members) {
      sum += rgb[i].cast<double>();
      out.leaf_material[i] = static_cast<uint16_t>(out.mean_rgb.size());
    }
    out.mean_rgb.push_back((sum / members.size()).cast<float>());
    out.leaves.push_back(members.size());
  }
  return out;
}

}  // namespace lumitree
