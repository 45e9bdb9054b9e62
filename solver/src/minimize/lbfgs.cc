// L-BFGS with exact gradients (paper §4.1), Armijo backtracking, flip-bounded steps.
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <vector>

#include "minimize/flip_barrier.h"
#include "minimize/solvers.h"
#include "trace.h"

namespace unfold::internal {

StatusOr<MinimizeResult> solve_lbfgs(const LeastSquaresProblem& p, Eigen::VectorXd* x, const MinimizeOptions& opt,
                                     const ProgressCallback& progress) {
  const auto t0 = Clock::now();
  MinimizeResult result;
  result.algorithm = "lbfgs";
  const int m = 10;
  std::vector<cplx> z, dz;
  p.to_z(*x, &z);
  const bool barrier = opt.prevent_flips && !p.flip_triangles.empty() && count_flips(p, z) == 0;
  auto gradient = [&](const std::vector<cplx>& zz, Eigen::VectorXd* grad) {
    return energy_and_gradient(p, zz, grad);
  };
  Eigen::VectorXd g, g_new, d;
  double energy = gradient(z, &g);
  std::deque<Eigen::VectorXd> S, Y;
  result.termination = Termination::kMaxIterations;
  for (int it = 1; it <= opt.max_iterations; ++it) {
    if (energy <= 1e-30 || g.norm() == 0) {
      result.termination = Termination::kConverged;
      break;
    }
    // Two-loop recursion.
    d = -g;
    std::vector<double> a(S.size());
    for (int k = static_cast<int>(S.size()) - 1; k >= 0; --k) {
      a[k] = S[k].dot(d) / Y[k].dot(S[k]);
      d -= a[k] * Y[k];
    }
    if (!S.empty()) d *= S.back().dot(Y.back()) / Y.back().squaredNorm();
    else d *= 1.0 / std::max(g.norm(), 1e-300) * std::max(1e-3, 1e-2 * x->lpNorm<Eigen::Infinity>());
    for (std::size_t k = 0; k < S.size(); ++k) {
      const double b = Y[k].dot(d) / Y[k].dot(S[k]);
      d += S[k] * (a[k] - b);
    }
    if (g.dot(d) >= 0) {  // not a descent direction: restart from steepest descent
      S.clear();
      Y.clear();
      d = -g * (1.0 / g.norm());
    }
    double alpha = 1;
    if (barrier) {
      step_to_dz(p, d, &dz);
      alpha = flip_free_step(p, z, dz);
    }
    bool accepted = false;
    Eigen::VectorXd x_new;
    std::vector<cplx> z_new;
    double e_new = energy;
    for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
      x_new = *x + alpha * d;
      p.to_z(x_new, &z_new);
      e_new = p.total_energy(z_new);
      if (e_new <= energy + 1e-4 * alpha * g.dot(d)) {
        accepted = true;
        break;
      }
    }
    result.iterations = it;
    if (!accepted) {
      result.termination = Termination::kNoProgress;
      break;
    }
    gradient(z_new, &g_new);
    S.push_back(x_new - *x);
    Y.push_back(g_new - g);
    if (Y.back().dot(S.back()) <= 1e-300) {
      S.pop_back();
      Y.pop_back();
    }
    if (static_cast<int>(S.size()) > m) {
      S.pop_front();
      Y.pop_front();
    }
    *x = x_new;
    z.swap(z_new);
    g = g_new;
    result.records.push_back({it, e_new, alpha, 0.0});
    if (progress && !progress({Stage::kSolving, it, e_new})) {
      result.termination = Termination::kCancelled;
      break;
    }
    const double decrease = energy - e_new;
    energy = e_new;
    if (decrease <= opt.tolerance * (energy + decrease)) {
      result.termination = Termination::kConverged;
      break;
    }
    if (opt.time_limit_s > 0 && seconds_since(t0) > opt.time_limit_s) {
      result.termination = Termination::kTimeLimit;
      break;
    }
  }
  return result;
}

}  // namespace unfold::internal
