#include "fit/highlight_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace lumitree {

NeighbourGraph BuildNeighbourGraph(const std::vector<Eigen::Vector2d>& p) {
  NeighbourGraph g;
  const int n = static_cast<int>(p.size());
  g.neighbours.assign(n, {-1, -1, -1, -1});
  for (int v = 0; v < n; ++v) {
    // Neighbours are local: a region whose nearest vertex is more than kMaxReach times farther
    // than v's nearest vertex overall has none. Without this, the far side of a sparse region
    // links two highlights, and one's brighter vertex would veto the other's peak.
    constexpr double kMaxReach = 4.0;
    double nearest2 = std::numeric_limits<double>::infinity();
    std::array<double, 4> best;
    best.fill(std::numeric_limits<double>::infinity());
    for (int u = 0; u < n; ++u) {
      if (u == v) continue;
      const Eigen::Vector2d d = p[u] - p[v];
      const double d2 = d.squaredNorm();
      if (d2 == 0.0) continue;  // coincident elements carry no direction
      nearest2 = std::min(nearest2, d2);
      // Regions split by the diagonals; ties on a diagonal go north/south.
      const int region =
          std::abs(d.y()) >= std::abs(d.x()) ? (d.y() > 0 ? 0 : 2) : (d.x() > 0 ? 1 : 3);
      if (d2 < best[region]) {
        best[region] = d2;
        g.neighbours[v][region] = u;
      }
    }
    for (int r = 0; r < 4; ++r) {
      if (best[r] > kMaxReach * kMaxReach * nearest2) g.neighbours[v][r] = -1;
    }
  }
  return g;
}

std::vector<int> FindPeaks(const NeighbourGraph& g, const std::vector<double>& b, double tol) {
  const int n = static_cast<int>(b.size());
  std::vector<int> plateau(n, -1);
  std::vector<int> peaks;
  for (int start = 0; start < n; ++start) {
    if (plateau[start] >= 0) continue;
    // Flood the plateau of `start` (zero gradients), noting any brighter neighbour.
    std::vector<int> members = {start}, stack = {start};
    plateau[start] = start;
    bool rising = false;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (int u : g.neighbours[v]) {
        if (u < 0) continue;
        if (b[u] > b[v] + tol) {
          rising = true;
        } else if (std::abs(b[u] - b[v]) <= tol && plateau[u] < 0) {
          plateau[u] = start;
          members.push_back(u);
          stack.push_back(u);
        }
      }
    }
    if (!rising) peaks.insert(peaks.end(), members.begin(), members.end());
  }
  std::sort(peaks.begin(), peaks.end());
  return peaks;
}

std::vector<int> GroupByFallingGradients(const NeighbourGraph& g, const std::vector<double>& b,
                                         const std::vector<int>& peaks, double tol) {
  std::vector<int> group(b.size(), -1);
  std::vector<int> order(peaks.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return b[peaks[x]] > b[peaks[y]]; });
  for (int k : order) {
    if (group[peaks[k]] >= 0) continue;  // a plateau member already taken by its plateau's group
    std::vector<int> stack = {peaks[k]};
    group[peaks[k]] = k;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (int u : g.neighbours[v]) {
        if (u >= 0 && group[u] < 0 && b[u] <= b[v] + tol) {
          group[u] = k;
          stack.push_back(u);
        }
      }
    }
  }
  return group;
}

}  // namespace lumitree
