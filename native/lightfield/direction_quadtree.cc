#include "lightfield/direction_quadtree.h"

#include <algorithm>
#include <cmath>

#include "lightfield/octree.h"

namespace lumitree {

bool IsPowerOfTwo(int v) { return v > 0 && (v & (v - 1)) == 0; }

Eigen::Vector2i DirectionQuadtree::ElementOf(const Eigen::Vector2d& disk, int edge) {
  auto cell = [edge](double u) {
    const int c = static_cast<int>(std::floor((u + 1.0) * 0.5 * edge));
    return std::clamp(c, 0, edge - 1);
  };
  return Eigen::Vector2i(cell(disk.x()), cell(disk.y()));
}

Eigen::Vector2d DirectionQuadtree::ElementCentre(int x, int y, int edge) {
  return Eigen::Vector2d((x + 0.5) / edge * 2.0 - 1.0, (y + 0.5) / edge * 2.0 - 1.0);
}

DirectionQuadtree DirectionQuadtree::Build(std::span<const LightFieldSample> samples,
                                           const DirectionFrame& frame, int edge_cells) {
  DirectionQuadtree q;
  q.edge_ = edge_cells;
  struct Keyed {
    uint32_t key;
    uint32_t index;
  };
  // Every leaf builds one from a few dozen samples: the scratch is kept per thread, and each
  // sample's direction is decoded once.
  thread_local std::vector<Keyed> keyed;
  thread_local std::vector<Eigen::Vector2i> cells;
  thread_local std::vector<Eigen::Vector3f> dirs;
  keyed.resize(samples.size());
  cells.resize(samples.size());
  dirs.resize(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    dirs[i] = samples[i].dir_to_camera();
    cells[i] = ElementOf(frame.ToDisk(dirs[i].cast<double>()), edge_cells);
    keyed[i] = {static_cast<uint32_t>(MortonEncode(cells[i].x(), cells[i].y(), 0)),
                static_cast<uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) {
    return a.key != b.key ? a.key < b.key : a.index < b.index;
  });
  // The elements are sized once: a model that keeps them (raw) holds no growth's slack.
  size_t distinct = 0;
  for (size_t i = 0; i < keyed.size(); ++i) distinct += i == 0 || keyed[i].key != keyed[i - 1].key;
  q.elements_.reserve(distinct);
  for (size_t i = 0; i < keyed.size(); ++i) {
    const auto& c = cells[keyed[i].index];
    if (i == 0 || keyed[i].key != keyed[i - 1].key) {
      QuadtreeElement e;
      e.x = static_cast<uint16_t>(c.x());
      e.y = static_cast<uint16_t>(c.y());
      e.dir = Eigen::Vector3f::Zero();
      q.elements_.push_back(e);
    }
    QuadtreeElement& e = q.elements_.back();
    e.rgb += samples[keyed[i].index].rgb();
    e.dir += dirs[keyed[i].index];
    ++e.count;
  }
  for (auto& e : q.elements_) {
    e.rgb /= static_cast<float>(e.count);
    e.dir.normalize();  // samples of one element lie within a few degrees: never near zero
  }
  return q;
}

const QuadtreeElement* DirectionQuadtree::Nearest(const Eigen::Vector2d& disk) const {
  const QuadtreeElement* best = nullptr;
  double best_d2 = 0.0;
  for (const auto& e : elements_) {
    const double d2 = (ElementCentre(e.x, e.y, edge_) - disk).squaredNorm();
    if (!best || d2 < best_d2) {
      best = &e;
      best_d2 = d2;
    }
  }
  return best;
}

}  // namespace lumitree
