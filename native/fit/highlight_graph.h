// Peak finding in a leaf's direction quadtree (the thesis, §3.3.1 and appendix A).
//
// The elements do not lie on a grid, so neighbours come from a graph: around each element a
// virtual cross (the diagonals) splits the disk into four regions, north, east, south and west,
// and the nearest element in each region is its neighbour (fig. 3.5), if it lies within 4 times
// the distance to the element's nearest neighbour overall. Gradients are brightness differences
// along the edges.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace lumitree {

struct NeighbourGraph {
  // neighbours[v][r]: the nearest vertex in region r (0 N, 1 E, 2 S, 3 W), or -1.
  std::vector<std::array<int, 4>> neighbours;
};

NeighbourGraph BuildNeighbourGraph(const std::vector<Eigen::Vector2d>& positions);

// Peak vertices (appendix A, FIND PEAKS with MARK PEAK): a vertex none of whose neighbours is
// brighter, where a plateau (vertices joined by zero gradients) is a peak only if no vertex of it
// has a brighter neighbour. Appendix A marks a plateau from any vertex without a rising gradient,
// which would also mark a shoulder; the text of 3.3.1 asks for the whole plateau to be refused,
// and that is what we do. Brightness equal within `tolerance` counts as a zero gradient.
std::vector<int> FindPeaks(const NeighbourGraph& graph, const std::vector<double>& brightness,
                           double tolerance);

// Groups by falling gradients (the thesis, §3.3.1): from each peak, in order of decreasing
// brightness, collect the vertices reachable by never-rising steps; each vertex joins at most one
// group. Returns the group (index into `peaks`) of every vertex, or -1.
std::vector<int> GroupByFallingGradients(const NeighbourGraph& graph,
                                         const std::vector<double>& brightness,
                                         const std::vector<int>& peaks, double tolerance);

}  // namespace lumitree
