// The damped Gauss-Newton / Newton solves of Levenberg-Marquardt: conjugate gradients
// preconditioned by a kept Cholesky factorisation (real, or the complex preconditioner).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <vector>

#include "energy/residuals.h"
#include "minimize/cholmod_settings.h"
#include "minimize/complex_preconditioner.h"
#include "minimize/normal_equations.h"
#include "minimize/solvers.h"
#include "trace.h"

namespace unfold::internal {

// Share of trace(J^T J) from the residuals that are not complex-linear (A, C, L, L', the
// barrier) at z: where it is large the complex preconditioner leaves out much of J^T J.
inline double real_residual_share(const LeastSquaresProblem& p, const std::vector<cplx>& z) {
  double r[2], g[2][8], linear = 0, other = 0;
  for (const Block& b : p.blocks) {
    const double s = p.scale[b.term];
    if (s == 0) continue;
    const int rows = eval_block(p, b, z, r, g);
    double t = 0;
    for (int row = 0; row < rows; ++row)
      for (int c = 0; c < 2 * b.nz; ++c) t += g[row][c] * g[row][c];
    (b.type == BlockType::kLinear ? linear : other) += s * t;
  }
  return other / std::max(linear + other, 1e-300);
}

// Solves (J^T J + lambda D) dx = -g. The factorisation of an earlier iterate's matrix is kept
// and used as the preconditioner of conjugate gradients: J^T J changes little between
// Gauss-Newton steps (H, the dominant term, is quadratic), so a few CG steps replace a new
// factorisation. The matrix is refactorised (numeric phase only) when CG stalls.
// CG stops at the relative residual set_forcing() asks for: an inexact Newton step, which
// Levenberg-Marquardt's acceptance test still guards (on camel_b's safeguard stages inexact
// steps also end lower than steps solved to 1e-8: E = 8.9e4 against 1.6e5).
class DampedSolver {
 public:
  // z: the start, where the share of the real residuals decides for the complex preconditioner.
  DampedSolver(const LeastSquaresProblem& p, const std::vector<cplx>& z) : p_(p) {
    configure_cholmod(
        &llt_.cholmod());  // a matrix that is not positive definite is reported by info()
    if (p.num_dofs >= kCompactComplexMinDofs) {
      const double share = real_residual_share(p, z);
      // Boundary vertices per sqrt(triangle): about 2.3 for a round disc of regular triangles.
      const double boundary_ratio =
          p.boundary_vertices > 0 && !p.flip_triangles.empty()
              ? p.boundary_vertices / std::sqrt(static_cast<double>(p.flip_triangles.size()))
              : std::numeric_limits<double>::infinity();
      if (trace_enabled())
        std::fprintf(stderr, "[unfold] real residual share %.4f, boundary ratio %.2f\n", share,
                     boundary_ratio);
      const bool large = p.num_dofs >= kComplexMinDofs && share < kComplexMaxRealShare;
      const bool compact =
          boundary_ratio <= kCompactBoundaryRatio && share < kCompactComplexMaxRealShare;
      if (large || compact) {
        // The two-level preconditioner from kTwoLevelMinPrimal primal unknowns on (below, the
        // whole system's factorisation costs little and its CG steps are fewer).
        int primal = 0;
        for (const auto& d : p.dual_prediction) primal += d.n == 0;
        // Only for H and A (abf_like, authalic): with the boundary terms (conformal_natural's L'
        // and B) the inexact steps led face.obj and spothead.obj into the flip barrier instead
        // of the minimum.
        bool h_and_a = true;
        for (int t = 0; t < kNumTerms; ++t)
          if (t != kTermConformal && t != kTermArea && p.scale[t] != 0) h_and_a = false;
        const bool two_level = two_level_enabled() && h_and_a && primal >= kTwoLevelMinPrimal;
        complex_ = std::make_unique<ComplexPreconditioner>(p, two_level);
      }
    }
  }

  // E, its gradient J^T r and the diagonal of the model (J^T J, with `newton` the second-order
  // term) at z, which apply() and solve() then use: on the complex preconditioner's pattern
  // while it serves, else the assembled real matrix (NormalEquations, built on first use).
  double evaluate(const std::vector<cplx>& z, Eigen::VectorXd* grad, bool newton) {
    z_ = z;
    eval_newton_ = newton;
    if (complex_ && complex_ok_) {
      ne_fresh_ = false;
      return complex_->assemble_real(z, newton, grad, &diagonal_);
    }
    return assemble_real_matrix(grad);
  }
  const Eigen::VectorXd& diagonal() const { return diagonal_; }
  // The model at the last evaluate()'s z times v.
  Eigen::VectorXd apply(const Eigen::VectorXd& v) const {
    if (complex_ && complex_ok_) return complex_->apply_real(v);
    return ne_->jtj().selfadjointView<Eigen::Upper>() * v;
  }

  // At the last evaluate()'s iterate (g its gradient, with its model); `point` numbers the
  // iterates.
  bool solve(int point, const Eigen::VectorXd& D, double lambda, const Eigen::VectorXd& g,
             Eigen::VectorXd* dx) {
    auto apply_damped = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return apply(v) + lambda * D.cwiseProduct(v);
    };
    if (complex_ && complex_ok_) {
      TraceTimer t("complex cg");
      auto precondition = [&](const Eigen::VectorXd& r) { return complex_->solve(r); };
      // The kept factorisation first (from an earlier iterate), a fresh one if CG is too slow.
      // With the two-level preconditioner the fresh one's CG goes on from the kept one's last
      // iterate (its steps are not lost); the whole system's starts again from zero.
      for (int attempt = 0; attempt < 2; ++attempt) {
        if (complex_point_ < 0 || attempt == 1) {
          complex_ok_ = complex_->factorize(z_, lambda, D, eval_newton_);
          complex_point_ = point;
          if (!complex_ok_) break;
        }
        // The two-level preconditioner: a fresh one gets all its steps; a kept one (from
        // another iterate or damping) is replaced when it is still far from the target after
        // kTwoLevelSlowCheck steps.
        const bool two_level = complex_->two_level();
        const int slow_check = !two_level ? 5 : complex_point_ == point ? -1 : kTwoLevelSlowCheck;
        if (pcg(apply_damped, precondition, g, two_level ? kMaxTwoLevelCg : kMaxComplexCg, dx,
                slow_check, two_level && attempt == 1))
          return true;
        if (complex_point_ == point) {
          // Fresh and still too slow: the real residuals (C, L, or A at a high weight)
          // dominate J^T J here; the real factorisation from now on.
          complex_ok_ = false;
          break;
        }
      }
    }
    if (!ne_fresh_) {
      Eigen::VectorXd grad;  // the same as g
      assemble_real_matrix(&grad);
    }
    SpMat& H = ne_->jtj();
    const std::vector<int>& diag_pos = ne_->diagonal();
    if (!analyzed_) {
      TraceTimer t("analyze pattern");
      llt_.analyzePattern(H);
      if (trace_enabled())
        std::fprintf(stderr, "[unfold] real n %d nnz(L) %.0f flops %.3g ordering %d\n",
                     int(H.rows()), llt_.cholmod().lnz, llt_.cholmod().fl,
                     llt_.cholmod().method[llt_.cholmod().selected].ordering);
      analyzed_ = true;
    }
    if (factored_) {
      TraceTimer t("cg");
      if (pcg(
              apply_damped,
              [&](const Eigen::VectorXd& r) -> Eigen::VectorXd { return llt_.solve(r); }, g, kMaxCg,
              dx))
        return true;
    }
    TraceTimer t("factorize");
    for (std::size_t d = 0; d < diag_pos.size(); ++d) H.valuePtr()[diag_pos[d]] += lambda * D[d];
    llt_.factorize(H);
    for (std::size_t d = 0; d < diag_pos.size(); ++d) H.valuePtr()[diag_pos[d]] -= lambda * D[d];
    ++factorizations_;
    factored_ = llt_.info() == Eigen::Success;
    if (!factored_) return false;
    *dx = llt_.solve(-g);
    return dx->allFinite();
  }
  int factorizations() const { return factorizations_; }
  // True while the two-level preconditioner serves.
  bool two_level() const { return complex_ && complex_ok_ && complex_->two_level(); }
  // From now on the complex preconditioner factorises the whole system (the path before the
  // two-level one): called where the flip barrier cuts a step, whose path along the barrier
  // depends on the inexact steps' directions (camelhead.off with the two-level steps ended
  // at another point of the barrier, angle error 0.030 against 0.025).
  void use_full_preconditioner() {
    if (!two_level()) return;
    complex_ = std::make_unique<ComplexPreconditioner>(p_, false);
    complex_point_ = -1;
    Eigen::VectorXd grad;  // the same as the last evaluate()'s: the real model on the new pattern
    complex_->assemble_real(z_, eval_newton_, &grad, &diagonal_);
  }
  // The two-level preconditioner unless the environment sets UNFOLD_FULL_PRECONDITIONER=1 (the
  // earlier path, kept for comparisons: bench/README.md).
  static bool two_level_enabled() {
    static const bool enabled = [] {
      const char* v = std::getenv("UNFOLD_FULL_PRECONDITIONER");
      return !(v && v[0] == '1');
    }();
    return enabled;
  }
  // Inexact Newton forcing term: CG's relative residual target for the next solves (clamped).
  void set_forcing(double eta) { forcing_ = std::clamp(eta, kMinForcing, kMaxForcing); }
  double forcing() const { return forcing_; }
  static constexpr double kMinForcing = 1e-4, kMaxForcing = 1e-1;

 private:
  // The real matrix at z_ (its pattern on first use), its diagonal; returns E.
  double assemble_real_matrix(Eigen::VectorXd* grad) {
    if (!ne_) {
      TraceTimer t("normal eq. pattern");
      ne_ = std::make_unique<NormalEquations>(p_);
    }
    const double e = ne_->assemble(z_, grad, eval_newton_);
    const SpMat& H = ne_->jtj();
    diagonal_.resize(p_.num_dofs);
    for (int d = 0; d < p_.num_dofs; ++d) diagonal_[d] = H.valuePtr()[ne_->diagonal()[d]];
    ne_fresh_ = true;
    return e;
  }

  // Preconditioned conjugate gradients from zero, or with `warm` from *dx (an earlier run's
  // last iterate, the residual target still relative to g). False when it converges too slowly
  // to beat a fresh factorisation; *dx then holds the last iterate.
  template <typename Apply, typename Precondition>
  bool pcg(const Apply& A, const Precondition& M, const Eigen::VectorXd& g, int max_it,
           Eigen::VectorXd* dx, int slow_check = 5, bool warm = false) const {
    const double tol = forcing_;
    const double r0 = g.norm();
    Eigen::VectorXd x, r;
    // The decrease of the quadratic model, -(g^T x + x^T A x / 2), from x = 0.
    double model_decrease = 0;
    if (warm && dx->size() == g.size() && dx->allFinite()) {
      x = *dx;
      const Eigen::VectorXd Ax = A(x);
      r = -g - Ax;
      model_decrease = -(g.dot(x) + 0.5 * x.dot(Ax));
      if (!(model_decrease > 0)) {  // not a descent: from zero
        x.setZero(g.size());
        r = -g;
        model_decrease = 0;
      }
    } else {
      x.setZero(g.size());
      r = -g;
    }
    Eigen::VectorXd z = M(r), p = z;
    double rz = r.dot(z);
    double previous_step_decrease = 0;
    for (int k = 0; k < max_it; ++k) {
      const Eigen::VectorXd Ap = A(p);
      const double pAp = p.dot(Ap);
      if (!(pAp > 0)) {
        if (trace_enabled()) std::fprintf(stderr, "[unfold] cg: pAp %g at step %d\n", pAp, k);
        dx->setZero(g.size());
        return false;
      }
      const double a = rz / pAp;
      x += a * p;
      r -= a * Ap;
      const double rn = r.norm();
      // Done at the relative residual tol, or once what is left of the model's decrease looks
      // below tol^2 of the decrease so far (the share a step solved to tol leaves undone,
      // set_forcing): each CG step lowers the model by a rz / 2, and the rest is estimated
      // from the last two as a geometric series. The residual test alone asked for 18 CG steps
      // on the last Gauss-Newton step of spothead.obj (default preset: 42 -> 17 CG steps in all,
      // E 2e-5 higher, within the tolerance; lilium 16 -> 10, face.obj 19 -> 16). Steps are
      // still judged by their actual decrease.
      const double step_decrease = 0.5 * a * rz;
      model_decrease += step_decrease;
      const double ratio = k > 0 ? step_decrease / previous_step_decrease : 1.0;
      previous_step_decrease = step_decrease;
      const double left =
          ratio < 1 ? step_decrease * ratio / (1 - ratio) : std::numeric_limits<double>::infinity();
      if (rn <= tol * r0 || left <= tol * tol * model_decrease) {
        if (trace_enabled()) std::fprintf(stderr, "[unfold] cg: %d iterations\n", k + 1);
        *dx = x;
        return dx->allFinite();
      }
      if (k == slow_check && rn > std::sqrt(tol) * r0)
        break;  // too slow to beat a fresh factorisation
      z = M(r);
      const double rz_new = r.dot(z);
      p = z + (rz_new / rz) * p;
      rz = rz_new;
    }
    if (trace_enabled()) std::fprintf(stderr, "[unfold] cg: too slow\n");
    *dx = x;
    return false;
  }

  static constexpr int kComplexMinDofs =
      50000;  // below: the real factorisation is faster (measured)
  // Above this share of trace(J^T J) from real residuals, CG with the complex preconditioner
  // stalled and fell back to the real factorisation (charts of a bumpy torus: 0.0156-0.016,
  // 0.3 s lost per chart), below it converged (face.obj 0.0093, camelhead 0.0057).
  static constexpr double kComplexMaxRealShare = 0.0125;
  // What the complex preconditioner leaves out, the part of the real residuals (A) that is not
  // rotation invariant, matters where H is soft: its near-null space is the boundary's freedom,
  // n_b + 2 directions. Where the boundary is short for the area (boundary ratio below), CG
  // converged in 3-22 steps on every shared curved disc up to a share of 0.02 (ratios 0.4-2.3)
  // and the complex factorisation, half the real one's flops, won from 5k unknowns (in one
  // process, best of 5+: snail 31.4 -> 26.4 ms, hemisphere 86 -> 62, lilium 156 -> 112, spothead
  // 320 -> 228); the bumpy torus' charts (ratios 4.3-14) stalled whatever their share.
  static constexpr int kCompactComplexMinDofs = 4000;
  static constexpr double kCompactBoundaryRatio = 3.0;
  static constexpr double kCompactComplexMaxRealShare = 0.025;
  static constexpr int kMaxCg = 20;
  static constexpr int kMaxComplexCg = 40;
  static constexpr int kMaxTwoLevelCg = 200;
  // Measured (default preset, one process each): on the 100k and 1M bumpy discs a kept
  // two-level preconditioner judged too slow at step 11 needed as many steps as the fresh one
  // (100k: 14), so its refactorisation (0.4 s at 100k, 7 s at 1M) and the 12 steps before it
  // were lost.
  static constexpr int kTwoLevelSlowCheck = 20;
  // Measured (one process each, default preset, the shared discs, load 8-10 on 2 cores): solve
  // ms full / two-level: snail (870 primal) 15 / 47, hemisphere (2k) 38 / 32, lilium (3.3k)
  // 72 / 79, spothead (4.5k) 249 / 133, face.obj (17k) 1147 / 709.
  static constexpr int kTwoLevelMinPrimal = 4000;
  double forcing_ = kMaxForcing;
  const LeastSquaresProblem& p_;
  std::vector<cplx> z_;       // the last evaluate()'s iterate
  bool eval_newton_ = false;  // ... and its model
  Eigen::VectorXd diagonal_;
  std::unique_ptr<NormalEquations> ne_;
  bool ne_fresh_ = false;  // ne_ holds the model at z_
  std::unique_ptr<ComplexPreconditioner> complex_;
  bool complex_ok_ = true;
  int complex_point_ = -1;
  Cholesky llt_;
  bool analyzed_ = false, factored_ = false;
  int factorizations_ = 0;
};

}  // namespace unfold::internal
