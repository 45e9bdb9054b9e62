// minimize() (minimize.h): the minimiser for the problem and the options.
#include "minimize/minimize.h"

#include "minimize/solvers.h"

namespace unfold::internal {

StatusOr<MinimizeResult> minimize(const LeastSquaresProblem& problem, Eigen::VectorXd* x,
                                  const MinimizeOptions& options, const ProgressCallback& progress) {
  if (problem.num_dofs == 0) {
    MinimizeResult r;
    r.algorithm = "none";
    return r;
  }
  if (options.algorithm == Algorithm::kLbfgs) return solve_lbfgs(problem, x, options, progress);
  if (problem.is_linear()) return solve_linear(problem, x);
  return solve_levenberg_marquardt(problem, x, options, progress);
}

}  // namespace unfold::internal
