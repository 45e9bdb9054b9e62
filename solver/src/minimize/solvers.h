// The minimisers behind minimize() (minimize.h), one file each, and what they share.
#pragma once

#include <chrono>

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>

#include "minimize/minimize.h"

namespace unfold::internal {

using SpMat = Eigen::SparseMatrix<double>;
using Clock = std::chrono::steady_clock;
using Cholesky = Eigen::CholmodSupernodalLLT<SpMat, Eigen::Upper>;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Every residual linear: one factorisation and iterative refinement (linear_solve.cc).
StatusOr<MinimizeResult> solve_linear(const LeastSquaresProblem& p, Eigen::VectorXd* x);

// Levenberg-Marquardt / Gauss-Newton, full Newton near the minimum (levenberg_marquardt.cc).
StatusOr<MinimizeResult> solve_levenberg_marquardt(const LeastSquaresProblem& p, Eigen::VectorXd* x,
                                                   const MinimizeOptions& opt, const ProgressCallback& progress);

// L-BFGS with exact gradients (lbfgs.cc).
StatusOr<MinimizeResult> solve_lbfgs(const LeastSquaresProblem& p, Eigen::VectorXd* x, const MinimizeOptions& opt,
                                     const ProgressCallback& progress);

}  // namespace unfold::internal
