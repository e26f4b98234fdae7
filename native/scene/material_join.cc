#include "scene/material_join.h"

#include <algorithm>
#include <map>
#include <numeric>

namespace lumitree {
namespace {

double Ratio(double a, double b) { return std::max(a, b) / std::max(std::min(a, b), 1e-12); }

// Leaf pairs (i in material a, j a 26-neighbour in material b, a < b) per pair of specular
// materials, each pair of leaves counted once.
std::map<std::pair<size_t, size_t>, size_t> TouchingLeaves(
    const Octree& octree, std::span<const uint16_t> leaf_material,
    std::span<const SceneMaterial> materials) {
  std::map<std::pair<size_t, size_t>, size_t> touching;
  const auto specular = [&](uint16_t m) {
    return m != GlobalAppearance::kNoMaterial && m < materials.size() && materials[m].specular();
  };
  for (size_t i = 0; i < leaf_material.size(); ++i) {
    const uint16_t a = leaf_material[i];
    if (!specular(a)) continue;
    octree.ForEachNeighbour(i, 1, [&](size_t j, const Eigen::Vector3i&) {
      const uint16_t b = leaf_material[j];
      if (j > i && b != a && specular(b)) ++touching[{std::min(a, b), std::max(a, b)}];
    });
  }
  return touching;
}

}  // namespace

bool LobesAgree(const SceneMaterial& a, const SceneMaterial& b, const MaterialJoinOptions& o) {
  if (!a.specular() || !b.specular() || a.shape != b.shape) return false;
  const double ma = a.specular_rgb.mean(), mb = b.specular_rgb.mean();
  const Eigen::Vector3f ca = a.specular_rgb / (3.0f * float(ma));
  const Eigen::Vector3f cb = b.specular_rgb / (3.0f * float(mb));
  return Ratio(a.exponent, b.exponent) <= o.max_exponent_ratio &&
         Ratio(ma, mb) <= o.max_specular_ratio &&
         (ca - cb).cwiseAbs().sum() <= o.max_specular_chroma_l1;
}

std::vector<std::vector<size_t>> MaterialsToJoin(const Octree& octree,
                                                 std::span<const uint16_t> leaf_material,
                                                 std::span<const SceneMaterial> materials,
                                                 const MaterialJoinOptions& o) {
  std::vector<size_t> root(materials.size());
  std::iota(root.begin(), root.end(), size_t{0});
  const auto find = [&](size_t x) {
    while (root[x] != x) x = root[x] = root[root[x]];
    return x;
  };
  for (const auto& [pair, leaves] : TouchingLeaves(octree, leaf_material, materials)) {
    if (leaves < o.min_touching_leaves) continue;
    if (!LobesAgree(materials[pair.first], materials[pair.second], o)) continue;
    const size_t a = find(pair.first), b = find(pair.second);
    if (a != b) root[std::max(a, b)] = std::min(a, b);  // the group's smallest is its root
  }
  std::map<size_t, std::vector<size_t>> groups;
  for (size_t m = 0; m < materials.size(); ++m) groups[find(m)].push_back(m);
  std::vector<std::vector<size_t>> out;
  for (auto& [first, members] : groups) {
    if (members.size() >= 2) out.push_back(std::move(members));
  }
  return out;
}

}  // namespace lumitree
