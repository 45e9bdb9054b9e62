// The minimisers (method.md §6) of the least-squares problem the energies produce
// (energy/problem.h): one linear solve when every residual is linear (linear_solve.cc),
// Levenberg-Marquardt on the normal equations with a supernodal Cholesky factorisation whose
// symbolic analysis is done once (levenberg_marquardt.cc), or L-BFGS, the paper's choice
// (lbfgs.cc). Every step is bounded by the flip barrier (flip_barrier.h).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "energy/problem.h"
#include "unfold/parameterize.h"

namespace unfold::internal {

struct MinimizeOptions {
  Algorithm algorithm = Algorithm::kGaussNewton;  // kLbfgs or kGaussNewton (kAuto resolved by caller)
  int max_iterations = 200;
  double tolerance = 1e-4;
  double time_limit_s = 0;
  bool prevent_flips = true;
};

struct MinimizeResult {
  Termination termination = Termination::kConverged;
  std::string algorithm;
  int iterations = 0;
  int factorizations = 0;  // numeric Cholesky factorisations
  int newton_from = 0;     // first iteration with full Newton steps (0: Gauss-Newton throughout)
  std::vector<IterationRecord> records;
};

// Minimises from x (in/out). A linear problem is solved exactly (plus iterative refinement).
StatusOr<MinimizeResult> minimize(const LeastSquaresProblem& problem, Eigen::VectorXd* x,
                                  const MinimizeOptions& options, const ProgressCallback& progress);

}  // namespace unfold::internal
