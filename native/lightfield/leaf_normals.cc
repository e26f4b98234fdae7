#include "lightfield/leaf_normals.h"

#include <Eigen/Eigenvalues>

#include "lightfield/light_field.h"
#include "util/parallel.h"

namespace lumitree {
namespace {

// Below this ratio of the middle to the largest eigenvalue, the neighbours lie on a line: any
// plane through it fits, so the plane's normal is meaningless (rank-deficient scatter).
constexpr double kCollinearRatio = 1e-3;

Eigen::Vector3f Unit(const Eigen::Vector3f& v) {
  const float n = v.norm();
  return n > 0.0f && std::isfinite(n) ? Eigen::Vector3f(v / n) : Eigen::Vector3f::UnitZ();
}

}  // namespace

LeafNormals EstimateLeafNormals(const Octree& octree,
                                std::span<const Eigen::Vector3f> leaf_position_m,
                                std::span<const Eigen::Vector3f> towards_cameras,
                                const NormalOptions& options) {
  const size_t n = octree.leaf_count();
  LeafNormals out;
  out.normal.assign(n, Eigen::Vector3f::UnitZ());
  out.source.assign(n, NormalSource::kViewFallback);
  const int r = std::max(1, options.radius_cells);
  ParallelFor(n, options.threads, [&](size_t i) {
    // Centred on the leaf's own point: the covariance is then well conditioned whatever the
    // scene's distance from the world origin.
    const Eigen::Vector3d origin = leaf_position_m[i].cast<double>();
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    octree.ForEachNeighbour(i, r, [&](size_t j, const Eigen::Vector3i&) {
      const Eigen::Vector3d p = leaf_position_m[j].cast<double>() - origin;
      scatter += p * p.transpose();
      sum += p;
      ++count;
    });
    const Eigen::Vector3f view = Unit(towards_cameras[i]);
    Eigen::Vector3f normal = view;
    bool plane = false;
    if (count >= options.min_leaves) {
      const Eigen::Vector3d mean = sum / count;
      const Eigen::Matrix3d cov = scatter / count - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // eigenvalues ascending
      const Eigen::Vector3d ev = eig.eigenvalues();
      if (eig.info() == Eigen::Success && ev(2) > 0.0 && ev(1) >= kCollinearRatio * ev(2)) {
        normal = eig.eigenvectors().col(0).cast<float>().normalized();
        plane = normal.allFinite();
      }
    }
    if (!plane) normal = view;
    // On the cameras' side: the samples vote through their summed direction.
    if (normal.dot(towards_cameras[i]) < 0.0f) normal = -normal;
    out.normal[i] = normal;
    out.source[i] = plane ? NormalSource::kPlane : NormalSource::kViewFallback;
  });
  for (NormalSource s : out.source) out.fallbacks += s == NormalSource::kViewFallback;
  return out;
}

LeafNormals EstimateLeafNormals(const LightField& lf, const NormalOptions& options) {
  if (lf.leaf_towards_cameras.size() == lf.leaf_count()) {
    return EstimateLeafNormals(lf.octree, lf.leaf_position_m, lf.leaf_towards_cameras, options);
  }
  std::vector<Eigen::Vector3f> towards(lf.leaf_count(), Eigen::Vector3f::Zero());
  ParallelFor(lf.leaf_count(), options.threads, [&](size_t i) {
    for (const LightFieldSample& s : lf.SamplesOf(i)) towards[i] += s.dir_to_camera();
  });
  return EstimateLeafNormals(lf.octree, lf.leaf_position_m, towards, options);
}

}  // namespace lumitree
