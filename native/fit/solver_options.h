// The Ceres settings of one kind of solve, held in that fit's options struct rather than written
// out at each ceres::Solve: the iteration cap, the threads and the linear solver; the rest is the
// same for every lumitree problem (silent).
#pragma once

#include <ceres/ceres.h>

#include "util/parallel.h"

namespace lumitree {

struct SolverOptions {
  int max_iterations = 50;
  int threads = 1;  // 0: every core
  // Dense QR suits a problem whose every residual reads most parameters. One that couples many
  // independent blocks through a few shared ones (each leaf reads its material's block and the
  // lights') has a Jacobian of mostly zeros, and sparse Cholesky solves it without them.
  ceres::LinearSolverType linear_solver = ceres::DENSE_QR;

  ceres::Solver::Options ToCeres() const {
    ceres::Solver::Options o;
    o.max_num_iterations = max_iterations;
    o.linear_solver_type = linear_solver;
    o.logging_type = ceres::SILENT;
    o.num_threads = ResolveThreads(threads);
    return o;
  }
};

}  // namespace lumitree
