// The Ceres settings of one kind of solve, held in that fit's options struct rather than written
// out at each ceres::Solve: the iteration cap and the threads; the rest is the same for every
// lumitree problem (small and dense: DENSE_QR; silent).
#pragma once

#include <ceres/ceres.h>

#include "util/parallel.h"

namespace lumitree {

struct SolverOptions {
  int max_iterations = 50;
  int threads = 1;  // 0: every core

  ceres::Solver::Options ToCeres() const {
    ceres::Solver::Options o;
    o.max_num_iterations = max_iterations;
    o.linear_solver_type = ceres::DENSE_QR;
    o.logging_type = ceres::SILENT;
    o.num_threads = ResolveThreads(threads);
    return o;
  }
};

}  // namespace lumitree
