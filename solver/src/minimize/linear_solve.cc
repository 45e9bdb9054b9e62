// Linear problems (every residual linear: H with fixed boundary or the Proposition 1
// constraints, LSCM): one factorisation, real or complex, and iterative refinement.
#include <algorithm>
#include <string>
#include <vector>

#include "energy/problem.h"
#include "minimize/cholmod_settings.h"
#include "minimize/complex_preconditioner.h"
#include "minimize/normal_equations.h"
#include "minimize/solvers.h"
#include "trace.h"

namespace unfold::internal {
namespace {

// Problem sizes (real variables) from which the complex factorisations pay off (measured on
// shared/meshes/disk: below, the real one is as fast or faster).
constexpr int kComplexLinearMinDofs = 20000;

// Solves a linear least-squares problem from x with `solve` (applies (J^T J)^{-1}), then
// refines iteratively while the normal equations are not met to 1e-10. They must hold to 1e-6
// at the end, relative to the size of their terms (g(x) = 2 (J^T J x + c), c from g(0));
// otherwise the system was numerically singular.
template <typename Solve>
StatusOr<MinimizeResult> refine_linear_solution(const LeastSquaresProblem& p, const Solve& solve, Eigen::VectorXd* x) {
  std::vector<cplx> z;
  Eigen::VectorXd g, g0;
  p.to_z(Eigen::VectorXd::Zero(p.num_dofs), &z);
  energy_and_gradient(p, z, &g0);
  p.to_z(*x, &z);
  energy_and_gradient(p, z, &g);
  double rel = 1;
  for (int round = 0; round < 3; ++round) {
    const Eigen::VectorXd dx = solve(Eigen::VectorXd(-0.5 * g));  // g = 2 J^T r
    if (!dx.allFinite()) return SolverFailed("the linear solve produced non-finite values");
    *x += dx;
    p.to_z(*x, &z);
    energy_and_gradient(p, z, &g);
    rel = g.norm() / std::max((g - g0).norm() + g0.norm(), 1e-300);
    if (rel <= 1e-10) break;
  }
  if (!(rel <= 1e-6))
    return SolverFailed("the linear system is numerically singular (relative residual of the normal equations " +
                        std::to_string(rel) + ")");
  MinimizeResult result;
  result.algorithm = "linear";
  result.termination = Termination::kLinearSolve;
  result.iterations = 1;
  result.records.push_back({1, p.total_energy(z), 1.0, 0.0});
  return result;
}

}  // namespace

StatusOr<MinimizeResult> solve_linear(const LeastSquaresProblem& p, Eigen::VectorXd* x) {
  TraceTimer trace("linear solve");
  const char* singular = "the linear system is singular (the boundary conditions leave the map undetermined)";
  if (p.num_dofs >= kComplexLinearMinDofs) {
    // Complex-linear problems (LSCM, H with complex pins): the exact complex factorisation,
    // half the work of the real one.
    ComplexPreconditioner cp(p);
    if (cp.exact()) {
      std::vector<cplx> z;
      p.to_z(*x, &z);
      if (!cp.factorize(z, 0.0, Eigen::VectorXd::Zero(p.num_dofs))) return SolverFailed(singular);
      return refine_linear_solution(p, [&](const Eigen::VectorXd& r) { return cp.solve(r); }, x);
    }
  }
  NormalEquations ne(p);
  std::vector<cplx> z;
  p.to_z(*x, &z);
  Eigen::VectorXd g;
  ne.assemble(z, &g);
  Cholesky llt;
  configure_cholmod(&llt.cholmod());  // singularity is reported below
  llt.compute(ne.jtj());
  if (llt.info() != Eigen::Success) return SolverFailed(singular);
  return refine_linear_solution(p, [&](const Eigen::VectorXd& r) -> Eigen::VectorXd { return llt.solve(r); }, x);
}

}  // namespace unfold::internal
