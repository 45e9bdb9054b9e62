// Levenberg-Marquardt on the normal equations (method.md §6): Gauss-Newton steps with a damping
// that Levenberg-Marquardt's acceptance test adapts, full Newton steps once Gauss-Newton
// converges linearly, every step bounded by the flip barrier.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "minimize/damped_solver.h"
#include "minimize/flip_barrier.h"
#include "minimize/solvers.h"
#include "trace.h"

namespace unfold::internal {
namespace {

constexpr int kBlockedSteps = 8;
// Gauss-Newton steps whose relative decreases shrink by less than this ratio (linear
// convergence) hand over to full Newton.
constexpr double kNewtonSwitchRatio = 0.25;
// ... unless the remaining decrease is near the tolerance already (a few more steps suffice).
constexpr double kNewtonMinDecrease = 10;
// Gain ratio (actual / predicted decrease) from which a step's decrease says how near the
// minimum is.
constexpr double kTrustedGain = 0.25;
constexpr double kNegligibleEnergyPerBlock = 1e-12;
// CG accuracy (relative residual) of a first step that the flip barrier cuts.
constexpr double kFirstBlockedForcing = 1e-3;
// The shrink ratio q assumed after the first full step, before a second one measures it (the
// shared curved discs measured 0.04-0.21): the second solve's accuracy follows from it. In one
// process against q = 1: face.obj 743 -> 697 ms, snail 19.8 -> 15.4, hemisphere 44.2 -> 41.6;
// the energies within 5e-5 of their earlier minima (the tolerance is 1e-4).
constexpr double kFirstShrink = 0.2;

// A solved step dx bounded by the flip barrier: *alpha, the largest fraction of it that keeps
// every flip triangle positively oriented. A step the barrier cuts is solved again at
// tight_forcing when the solver's was looser (the path along the barrier bends with the
// direction, so it gets the accurate solve of the blocked steps). False when that solve fails.
bool bound_by_flip_barrier(const LeastSquaresProblem& p, const std::vector<cplx>& z, int point,
                           const Eigen::VectorXd& D, double lambda, const Eigen::VectorXd& g, double tight_forcing,
                           DampedSolver* solver_out, Eigen::VectorXd* dx_out, std::vector<cplx>* dz_out,
                           double* alpha_out) {
  DampedSolver& solver = *solver_out;
  Eigen::VectorXd& dx = *dx_out;
  std::vector<cplx>& dz = *dz_out;
  double& alpha = *alpha_out;
  bool solved = true;
  step_to_dz(p, dx, &dz);
  alpha = flip_free_step(p, z, dz);
  // Cut with the two-level preconditioner: the whole system's from now on, and this step again.
  const bool switched = alpha < 1 && solver.two_level();
  if (switched) solver.use_full_preconditioner();
  if (alpha < 1 && (solver.forcing() > tight_forcing || switched)) {
    solver.set_forcing(std::min(solver.forcing(), tight_forcing));
    solved = solver.solve(point, D, lambda, g, &dx);
    if (solved) {
      step_to_dz(p, dx, &dz);
      alpha = flip_free_step(p, z, dz);
    }
  }
  return solved;
}

// x + alpha dx (z_new its layout), keeping the boundary simple: the step is halved, at most 30
// times, while it makes the boundary loop cross itself.
Eigen::VectorXd step_keeping_boundary_simple(const LeastSquaresProblem& p, const Eigen::VectorXd& x,
                                             const Eigen::VectorXd& dx, double* alpha_out,
                                             std::vector<cplx>* z_new_out) {
  double& alpha = *alpha_out;
  std::vector<cplx>& z_new = *z_new_out;
  Eigen::VectorXd x_new = x + alpha * dx;
  p.to_z(x_new, &z_new);
  for (int tries = 0; !p.boundary_loop.empty() && tries < 30 &&
                      polyline_self_intersects(z_new, p.boundary_loop); ++tries) {
    alpha *= 0.5;
    x_new = x + alpha * dx;
    p.to_z(x_new, &z_new);
  }
  return x_new;
}

}  // namespace

StatusOr<MinimizeResult> solve_levenberg_marquardt(const LeastSquaresProblem& p, Eigen::VectorXd* x,
                                                   const MinimizeOptions& opt, const ProgressCallback& progress) {
  const auto t0 = Clock::now();
  MinimizeResult result;
  result.algorithm = "gauss_newton";
  {
    // Converged at once when E is negligible (below), before any set-up.
    std::vector<cplx> z0;
    p.to_z(*x, &z0);
    if (p.total_energy(z0) <= kNegligibleEnergyPerBlock * static_cast<double>(p.blocks.size())) {
      result.termination = Termination::kConverged;
      return result;
    }
  }
  std::vector<cplx> z, dz, z_new;
  p.to_z(*x, &z);
  const bool barrier = opt.prevent_flips && !p.flip_triangles.empty() && count_flips(p, z) == 0;
  Eigen::VectorXd g, D(p.num_dofs), dx;
  // Full Newton: once Gauss-Newton converges only linearly (a large-residual minimum, where A
  // holds most of E: charts of a curved closed surface took up to 200 Gauss-Newton steps that
  // each lowered E by 0.5%), the second-order term of the quadratic residuals joins J^T J, the
  // exact Hessian. Where it is not positive definite, Gauss-Newton for the rest of the solve.
  bool newton_possible = false;
  for (const Block& b : p.blocks)
    if (has_second_derivatives(b.type) && p.scale[b.term] != 0) newton_possible = true;
  bool newton = false, newton_tried = false;
  DampedSolver solver(p, z);
  double energy = solver.evaluate(z, &g, false);
  int point = 0;  // numbers the accepted iterates
  // CG accuracy of the solves the flip barrier cuts (the full steps': set_forcing below). The
  // first solve is loose (the solver's default, kMaxForcing), and solved again at this accuracy
  // if the barrier cuts it.
  double tight_forcing = kFirstBlockedForcing;
  double lambda = 1e-6, nu = 2;
  bool fresh = true;  // H and g belong to the current x
  int blocked = 0;    // consecutive steps cut short by the flip barrier that barely lower E
  int blocked_below_tolerance = 0;
  double previous_full_step_decrease = 0;  // relative decrease of the previous step if unblocked
  result.termination = Termination::kMaxIterations;
  for (int it = 1; it <= opt.max_iterations; ++it) {
    if (!fresh) {
      energy = solver.evaluate(z, &g, newton);
      fresh = true;
    }
    // Converged at once when E is negligible: below kNegligibleEnergyPerBlock per residual
    // block (the terms are normalised, method.md §5: about 1e-6 relative per residual, angle
    // errors of 1e-6 rad), e.g. a planar disc from its exact LSCM start.
    if (energy <= kNegligibleEnergyPerBlock * static_cast<double>(p.blocks.size())) {
      result.termination = Termination::kConverged;
      break;
    }
    // Marquardt scaling by the diagonal, floored so that no variable is left undamped.
    auto marquardt_scaling = [&] {
      double max_diag = 0;
      const Eigen::VectorXd& diag = solver.diagonal();
      for (int d = 0; d < p.num_dofs; ++d) max_diag = std::max(max_diag, diag[d]);
      for (int d = 0; d < p.num_dofs; ++d) D[d] = std::max(diag[d], 1e-12 * max_diag);
    };
    marquardt_scaling();
    bool accepted = false;
    double alpha = 1, e_new = energy, gain = 0;
    while (!accepted) {
      bool solved = solver.solve(point, D, lambda, g, &dx);
      if (!solved && newton) {
        // The exact Hessian is indefinite here: Gauss-Newton from now on.
        newton = false;
        energy = solver.evaluate(z, &g, false);
        marquardt_scaling();
        if (trace_enabled()) std::fprintf(stderr, "[unfold] newton: not positive definite, gauss-newton\n");
        continue;
      }
      if (solved && barrier)
        solved = bound_by_flip_barrier(p, z, point, D, lambda, g, tight_forcing, &solver, &dx, &dz, &alpha);
      else if (solved)
        alpha = 1;
      if (solved) {
        Eigen::VectorXd x_new = step_keeping_boundary_simple(p, *x, dx, &alpha, &z_new);
        e_new = p.total_energy(z_new);
        const double hd = dx.dot(solver.apply(dx));
        const double predicted = -(2 * alpha * g.dot(dx) + alpha * alpha * hd);
        const double rho = predicted > 0 ? (energy - e_new) / predicted : -1;
        if (e_new < energy && rho > 0) {
          accepted = true;
          gain = rho;
          *x = x_new;
          z.swap(z_new);
          ++point;
          lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2 * rho - 1, 3));
          // Blocked by the flip barrier: take shorter, bending steps, the more so the shorter
          // the cut (a step cut to alpha asks for about 1/alpha more damping).
          if (alpha < 1) lambda *= std::max(4.0, 1.0 / alpha);
          lambda = std::max(lambda, 1e-15);
          nu = 2;
          break;
        }
      }
      // A rejected step after an accepted one: the Gauss-Newton model over-predicted the
      // decrease, the second-order term of the residuals matters here (a large-residual
      // minimum). Full Newton from here, once, instead of damping Gauss-Newton further (cat_head,
      // default preset: 6 steps and 11 linear solves -> 5 steps and 6, E 261.667 -> 261.649, its
      // minimum to 1e-6 from three starts; the shared discs without a rejection are unchanged).
      if (newton_possible && !newton && !newton_tried && point > 0) {
        newton = true;
        newton_tried = true;
        result.newton_from = it;
        energy = solver.evaluate(z, &g, true);
        marquardt_scaling();
        if (trace_enabled()) std::fprintf(stderr, "[unfold] step rejected: newton from iteration %d\n", it);
        continue;
      }
      lambda *= nu;
      nu *= 2;
      if (lambda > 1e16) break;
    }
    result.iterations = it;
    if (!accepted) {
      result.termination = Termination::kNoProgress;
      break;
    }
    result.records.push_back({it, e_new, alpha, lambda});
    if (trace_enabled())
      std::fprintf(stderr, "[unfold] iteration %d: E %.10g (relative decrease %.2e), step %.3g, lambda %.2e, gain %.3f\n",
                   it, e_new, (energy - e_new) / energy, alpha, lambda, gain);
    const double decrease = energy - e_new;
    fresh = false;
    if (progress && !progress({Stage::kSolving, it, e_new})) {
      result.termination = Termination::kCancelled;
      break;
    }
    energy = e_new;
    // Converged: an unblocked step that barely lowers E, or that barely moves the layout; or
    // two full steps in a row whose relative decreases shrink so fast (ratio q <= 0.1, the
    // Gauss-Newton regime) that the next one, about q times this one, would be below the
    // tolerance: computing it would only confirm convergence. The decrease tests need a step
    // whose decrease the quadratic model predicted (gain ratio >= kTrustedGain): a small decrease
    // the model overestimated 50-fold says the model is off, not that the minimum is near (a
    // torus strip "converged" there at an energy 6% above its minimum).
    const double moved = alpha * dx.lpNorm<Eigen::Infinity>() / std::max(x->lpNorm<Eigen::Infinity>(), 1e-300);
    const double rel_decrease = decrease / (energy + decrease);
    const double q = previous_full_step_decrease > 0 ? rel_decrease / previous_full_step_decrease : 1.0;
    const bool trusted = gain >= kTrustedGain;
    if (alpha == 1 && (moved <= 1e-2 * opt.tolerance ||
                       (trusted && (rel_decrease <= opt.tolerance || (q <= 0.1 && q * rel_decrease <= opt.tolerance))))) {
      result.termination = Termination::kConverged;
      break;
    }
    if (newton_possible && !newton && !newton_tried && alpha == 1 && previous_full_step_decrease > 0 &&
        q > kNewtonSwitchRatio && rel_decrease > kNewtonMinDecrease * opt.tolerance) {
      newton = true;
      newton_tried = true;  // once: an indefinite Hessian turns it off for good
      result.newton_from = it + 1;
      if (trace_enabled()) std::fprintf(stderr, "[unfold] newton from iteration %d\n", it + 1);
    }
    previous_full_step_decrease = alpha == 1 ? rel_decrease : 0.0;
    // CG's accuracy for the next step. A step solved to a relative residual eta leaves about
    // eta^2 of its decrease undone: after a full step, eta = sqrt(tolerance / the next decrease
    // predicted from q) leaves about the tolerance (the convergence tests above judge the
    // decrease). Steps the flip barrier cuts keep the accuracy of the earlier rule, about as
    // accurate as the decrease is small: the barrier's path depends on the directions.
    tight_forcing = std::clamp(0.1 * rel_decrease, DampedSolver::kMinForcing, DampedSolver::kMaxForcing);
    const double next_decrease =
        alpha == 1 && q < 1 ? q * rel_decrease : (alpha == 1 && it == 1 ? kFirstShrink : 1.0) * rel_decrease;
    solver.set_forcing(alpha < 1 ? tight_forcing : std::sqrt(opt.tolerance / std::max(next_decrease, 1e-300)));
    // Pressing against the flip barrier: the minimum of E lies beyond a fold. Stop once the
    // barrier has cut kBlockedSteps steps in a row that each lowered E by less than 0.1%.
    // Two blocked steps in a row below the tolerance are enough.
    blocked = (alpha < 1 && decrease <= 1e-3 * (energy + decrease)) ? blocked + 1 : 0;
    blocked_below_tolerance = (alpha < 1 && rel_decrease <= opt.tolerance) ? blocked_below_tolerance + 1 : 0;
    if (blocked >= kBlockedSteps || blocked_below_tolerance >= 2) {
      result.termination = Termination::kFlipBarrier;
      break;
    }
    if (opt.time_limit_s > 0 && seconds_since(t0) > opt.time_limit_s) {
      result.termination = Termination::kTimeLimit;
      break;
    }
  }
  result.factorizations = solver.factorizations();
  return result;
}

}  // namespace unfold::internal
