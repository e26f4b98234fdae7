// The per-leaf direction quadtree of the thesis (§2.2, §2.3, fig. 2.5): sample directions mapped
// into the unit disk (geometry/direction_map.h) and binned into an edge x edge grid of quadtree
// elements. Stored as a linear quadtree: occupied elements only, sorted by Morton key (the order
// of a depth-first quadtree walk). Samples that fall into one element are averaged; the thesis
// overwrote them, which keeps an arbitrary one.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "geometry/direction_map.h"
#include "lightfield/sample.h"

namespace lumitree {

struct QuadtreeElement {
  uint16_t x = 0;  // column, 0 at the disk's left (-1)
  uint16_t y = 0;  // row, 0 at the disk's bottom (-1): the thesis's origin is the lower left
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();  // mean of the samples in the element
  uint32_t count = 0;
  // Mean direction of the samples (unit, world): finer than the element's centre, which the fits
  // use; not stored in model files.
  Eigen::Vector3f dir = Eigen::Vector3f::UnitZ();
};

class DirectionQuadtree {
 public:
  static constexpr int kMaxEdge = 4096;

  // `edge_cells` is a power of two in [2, kMaxEdge].
  static DirectionQuadtree Build(std::span<const LightFieldSample> samples,
                                 const DirectionFrame& frame, int edge_cells);

  int edge_cells() const { return edge_; }
  const std::vector<QuadtreeElement>& elements() const { return elements_; }

  // Element coordinates of a disk point (clamped onto the grid).
  static Eigen::Vector2i ElementOf(const Eigen::Vector2d& disk, int edge_cells);
  // Disk coordinates of an element's centre.
  static Eigen::Vector2d ElementCentre(int x, int y, int edge_cells);

  // The occupied element whose centre is nearest to the disk point; nullptr when empty.
  const QuadtreeElement* Nearest(const Eigen::Vector2d& disk) const;

 private:
  int edge_ = 0;
  std::vector<QuadtreeElement> elements_;
};

bool IsPowerOfTwo(int v);

}  // namespace lumitree
