#include "fit/sh_fit.h"

#include <Eigen/Dense>

#include "appearance/sh_basis.h"

namespace lumitree {

std::vector<float> FitShLeaf(const LeafObservations& leaf, int degree) {
  const int k = ShCoefficients(degree);
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(k, k);
  Eigen::MatrixXd atb = Eigen::MatrixXd::Zero(k, 3);
  double basis[16];
  for (const auto& o : leaf.obs) {
    ShBasis(degree, o.dir, basis);
    const Eigen::Map<const Eigen::VectorXd> y(basis, k);
    ata.noalias() += o.weight * y * y.transpose();
    atb.noalias() += o.weight * y * o.rgb.transpose();
  }
  std::vector<float> out(3 * k, 0.0f);
  if (leaf.obs.empty()) return out;
  const double lambda = kShRidge * ata.diagonal().mean();
  for (int i = 1; i < k; ++i) ata(i, i) += lambda;
  // A single observation (or all in one direction) leaves the DC block alone to carry it: add a
  // tiny ridge there too so LDLT never divides by zero.
  ata(0, 0) += 1e-12 * ata(0, 0) + 1e-12;
  const Eigen::MatrixXd x = ata.ldlt().solve(atb);
  for (int i = 0; i < k; ++i) {
    for (int c = 0; c < 3; ++c)
      out[3 * i + c] = std::isfinite(x(i, c)) ? static_cast<float>(x(i, c)) : 0.0f;
  }
  return out;
}

}  // namespace lumitree
