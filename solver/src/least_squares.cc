// Sparse nonlinear least squares for the energies of method.md §5, as §6 suggests:
// Gauss-Newton / Levenberg-Marquardt on J^T J with CHOLMOD's supernodal Cholesky (symbolic
// analysis once, numeric factorisation per iteration), L-BFGS with exact gradients (the paper's
// minimiser), and an exact solve for linear problems (H with fixed boundary or the Proposition 1
// constraints). A flip barrier limits every step so no UV triangle changes orientation
// (the step bound of Smith & Schaefer 2015), starting from a flip-free layout.
#include "least_squares.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>

namespace unfold::internal {
namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Clock = std::chrono::steady_clock;

inline double cross(cplx a, cplx b) { return a.real() * b.imag() - a.imag() * b.real(); }

// Residual rows of a block and their gradients w.r.t. the block's real coordinates
// (Re z_var0, Im z_var0, Re z_var1, ...). Returns the number of rows (1 or 2).
int eval_block(const Block& b, const std::vector<cplx>& z, double r[2], double g[2][8]) {
  switch (b.type) {
    case BlockType::kLinear: {
      cplx s = 0;
      for (int k = 0; k < b.nz; ++k) {
        s += b.coef[k] * z[b.var[k]];
        const double a = b.coef[k].real(), c = b.coef[k].imag();
        g[0][2 * k] = a;
        g[0][2 * k + 1] = -c;
        g[1][2 * k] = c;
        g[1][2 * k + 1] = a;
      }
      r[0] = s.real();
      r[1] = s.imag();
      return 2;
    }
    case BlockType::kArea: {
      const cplx p = z[b.var[1]] - z[b.var[0]], q = z[b.var[2]] - z[b.var[0]];
      r[0] = cross(p, q) - b.target;
      g[0][2] = q.imag();
      g[0][3] = -q.real();
      g[0][4] = -p.imag();
      g[0][5] = p.real();
      g[0][0] = -(g[0][2] + g[0][4]);
      g[0][1] = -(g[0][3] + g[0][5]);
      return 1;
    }
    case BlockType::kCircle: {
      const cplx p = z[b.var[0]];
      r[0] = std::norm(p) - 1.0;
      g[0][0] = 2 * p.real();
      g[0][1] = 2 * p.imag();
      return 1;
    }
    case BlockType::kBarrier: {
      const cplx p = z[b.var[1]] - z[b.var[0]], q = z[b.var[2]] - z[b.var[0]];
      const double c = cross(p, q);
      r[0] = b.target / c - 1.0;
      const double k = -b.target / (c * c);
      g[0][2] = k * q.imag();
      g[0][3] = -k * q.real();
      g[0][4] = -k * p.imag();
      g[0][5] = k * p.real();
      g[0][0] = -(g[0][2] + g[0][4]);
      g[0][1] = -(g[0][3] + g[0][5]);
      return 1;
    }
    case BlockType::kLength: {
      const cplx d = z[b.var[0]] - z[b.var[1]];
      r[0] = std::norm(d) - b.target;
      g[0][0] = 2 * d.real();
      g[0][1] = 2 * d.imag();
      g[0][2] = -2 * d.real();
      g[0][3] = -2 * d.imag();
      return 1;
    }
  }
  return 0;
}

double block_energy(const Block& b, const std::vector<cplx>& z) {
  switch (b.type) {
    case BlockType::kLinear: {
      cplx s = 0;
      for (int k = 0; k < b.nz; ++k) s += b.coef[k] * z[b.var[k]];
      return std::norm(s);
    }
    case BlockType::kArea: {
      const double r = cross(z[b.var[1]] - z[b.var[0]], z[b.var[2]] - z[b.var[0]]) - b.target;
      return r * r;
    }
    case BlockType::kCircle: {
      const double r = std::norm(z[b.var[0]]) - 1.0;
      return r * r;
    }
    case BlockType::kLength: {
      const double r = std::norm(z[b.var[0]] - z[b.var[1]]) - b.target;
      return r * r;
    }
    case BlockType::kBarrier: {
      const double c = cross(z[b.var[1]] - z[b.var[0]], z[b.var[2]] - z[b.var[0]]);
      if (!(c > 0)) return std::numeric_limits<double>::infinity();
      const double r = b.target / c - 1.0;
      return r * r;
    }
  }
  return 0;
}

// The sparsity of J over the free variables, with J^T J assembled straight into a fixed
// upper-triangular pattern (no sparse matrix products per iteration).
class NormalEquations {
 public:
  explicit NormalEquations(const LeastSquaresProblem& p) : p_(p) { build(); }

  // Fills jtj_ values, grad (J^T r) and returns the energy sum of scale * r^2.
  double assemble(const std::vector<cplx>& z, Eigen::VectorXd* grad) {
    std::fill(jtj_.valuePtr(), jtj_.valuePtr() + jtj_.nonZeros(), 0.0);
    grad->setZero(p_.num_dofs);
    double energy = 0, r[2], g[2][8], jl[2][16];
    for (std::size_t bi = 0; bi < p_.blocks.size(); ++bi) {
      const Block& b = p_.blocks[bi];
      const int rows = eval_block(b, z, r, g);
      const double s = std::sqrt(p_.scale[b.term]);
      const int d0 = dof_begin_[bi], nd = dof_begin_[bi + 1] - d0;
      for (int row = 0; row < rows; ++row) {
        r[row] *= s;
        energy += r[row] * r[row];
        std::fill(jl[row], jl[row] + nd, 0.0);
        const int nc = 2 * b.nz;
        for (int c = 0; c < nc; ++c) {
          const double gc = g[row][c] * s;
          const int slot = coord_begin_[bi] + 2 * c;
          for (int t = 0; t < 2; ++t)
            if (coord_local_[slot + t] >= 0) jl[row][coord_local_[slot + t]] += gc * coord_w_[slot + t];
        }
        for (int a = 0; a < nd; ++a) (*grad)[dofs_[d0 + a]] += r[row] * jl[row][a];
      }
      const int* pos = &pos_[pos_begin_[bi]];
      double* val = jtj_.valuePtr();
      for (int a = 0; a < nd; ++a)
        for (int c = a; c < nd; ++c) {
          double v = 0;
          for (int row = 0; row < rows; ++row) v += jl[row][a] * jl[row][c];
          val[*pos++] += v;
        }
    }
    return energy;
  }

  SpMat& jtj() { return jtj_; }
  const std::vector<int>& diagonal() const { return diag_; }

 private:
  void build() {
    const auto& blocks = p_.blocks;
    dof_begin_.assign(blocks.size() + 1, 0);
    coord_begin_.assign(blocks.size() + 1, 0);
    std::vector<int> local;
    for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
      const Block& b = blocks[bi];
      local.clear();
      for (int k = 0; k < b.nz; ++k)
        for (int d = 0; d < 2; ++d) {
          const CoordMap& cm = p_.coords[2 * b.var[k] + d];
          for (int t = 0; t < cm.n; ++t) local.push_back(cm.dof[t]);
        }
      std::sort(local.begin(), local.end());
      local.erase(std::unique(local.begin(), local.end()), local.end());
      dofs_.insert(dofs_.end(), local.begin(), local.end());
      dof_begin_[bi + 1] = static_cast<int>(dofs_.size());
      for (int k = 0; k < b.nz; ++k)
        for (int d = 0; d < 2; ++d) {
          const CoordMap& cm = p_.coords[2 * b.var[k] + d];
          for (int t = 0; t < 2; ++t) {
            if (t < cm.n) {
              coord_local_.push_back(static_cast<std::int8_t>(
                  std::lower_bound(local.begin(), local.end(), cm.dof[t]) - local.begin()));
              coord_w_.push_back(cm.w[t]);
            } else {
              coord_local_.push_back(-1);
              coord_w_.push_back(0);
            }
          }
        }
      coord_begin_[bi + 1] = static_cast<int>(coord_local_.size());
    }
    // Pattern: every (a <= c) pair of each block's dofs, plus the full diagonal, built column
    // by column (counting sort of the pairs by column, then sort + unique within each column).
    const int n = p_.num_dofs;
    std::vector<int> count(n + 1, 0);
    for (int d = 0; d < n; ++d) ++count[d + 1];
    for (std::size_t bi = 0; bi < blocks.size(); ++bi)
      for (int a = dof_begin_[bi]; a < dof_begin_[bi + 1]; ++a)
        for (int c = a; c < dof_begin_[bi + 1]; ++c) ++count[dofs_[c] + 1];
    for (int d = 0; d < n; ++d) count[d + 1] += count[d];
    std::vector<int> rows(count[n]), fill(count.begin(), count.end() - 1);
    for (int d = 0; d < n; ++d) rows[fill[d]++] = d;
    for (std::size_t bi = 0; bi < blocks.size(); ++bi)
      for (int a = dof_begin_[bi]; a < dof_begin_[bi + 1]; ++a)
        for (int c = a; c < dof_begin_[bi + 1]; ++c) rows[fill[dofs_[c]]++] = dofs_[a];
    std::vector<int> outer(n + 1, 0), inner;
    inner.reserve(rows.size() / 2);
    for (int col = 0; col < n; ++col) {
      auto first = rows.begin() + count[col], last = rows.begin() + count[col + 1];
      std::sort(first, last);
      last = std::unique(first, last);
      inner.insert(inner.end(), first, last);
      outer[col + 1] = static_cast<int>(inner.size());
    }
    std::vector<double> values(inner.size(), 0.0);
    jtj_ = Eigen::Map<const SpMat>(n, n, static_cast<Eigen::Index>(inner.size()), outer.data(), inner.data(),
                                   values.data());
    jtj_.makeCompressed();
    auto find = [&](int row, int col) {
      const int* begin = jtj_.innerIndexPtr() + jtj_.outerIndexPtr()[col];
      const int* end = jtj_.innerIndexPtr() + jtj_.outerIndexPtr()[col + 1];
      return static_cast<int>(std::lower_bound(begin, end, row) - jtj_.innerIndexPtr());
    };
    pos_begin_.assign(blocks.size() + 1, 0);
    for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
      for (int a = dof_begin_[bi]; a < dof_begin_[bi + 1]; ++a)
        for (int c = a; c < dof_begin_[bi + 1]; ++c) pos_.push_back(find(dofs_[a], dofs_[c]));
      pos_begin_[bi + 1] = static_cast<int>(pos_.size());
    }
    diag_.resize(p_.num_dofs);
    for (int d = 0; d < p_.num_dofs; ++d) diag_[d] = find(d, d);
  }

  const LeastSquaresProblem& p_;
  std::vector<int> dof_begin_, dofs_, coord_begin_, pos_begin_, pos_, diag_;
  std::vector<std::int8_t> coord_local_;
  std::vector<double> coord_w_;
  SpMat jtj_;
};

// Linear part of the coordinate map: dz for a step dx.
void step_to_dz(const LeastSquaresProblem& p, const Eigen::VectorXd& dx, std::vector<cplx>* dz) {
  dz->assign(p.num_unknowns, 0.0);
  for (int u = 0; u < p.num_unknowns; ++u) {
    double c[2];
    for (int d = 0; d < 2; ++d) {
      const CoordMap& m = p.coords[2 * u + d];
      c[d] = 0;
      for (int t = 0; t < m.n; ++t) c[d] += m.w[t] * dx[m.dof[t]];
    }
    (*dz)[u] = cplx(c[0], c[1]);
  }
}

// Largest step fraction in (0, 1] that keeps every flip triangle positively oriented
// (0.8 of the first root of its signed area along the step).
double flip_free_step(const LeastSquaresProblem& p, const std::vector<cplx>& z, const std::vector<cplx>& dz) {
  double alpha = 1.0;
  for (const auto& t : p.flip_triangles) {
    const cplx a = z[t[1]] - z[t[0]], b = z[t[2]] - z[t[0]];
    const cplx da = dz[t[1]] - dz[t[0]], db = dz[t[2]] - dz[t[0]];
    const double c0 = cross(a, b), c1 = cross(a, db) + cross(da, b), c2 = cross(da, db);
    double root = std::numeric_limits<double>::infinity();
    if (std::abs(c2) < 1e-300 * (std::abs(c0) + std::abs(c1))) {
      if (c1 < 0) root = -c0 / c1;
    } else {
      const double disc = c1 * c1 - 4 * c0 * c2;
      if (disc >= 0) {
        const double sq = std::sqrt(disc);
        // Numerically stable roots.
        const double q = -0.5 * (c1 + (c1 >= 0 ? sq : -sq));
        const double r1 = q / c2, r2 = q != 0 ? c0 / q : std::numeric_limits<double>::infinity();
        for (double rr : {r1, r2})
          if (rr > 0) root = std::min(root, rr);
      }
    }
    if (root < 1.25) alpha = std::min(alpha, 0.8 * root);
  }
  return alpha;
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

using Cholesky = Eigen::CholmodSupernodalLLT<SpMat, Eigen::Upper>;

StatusOr<MinimizeResult> solve_linear(const LeastSquaresProblem& p, Eigen::VectorXd* x) {
  MinimizeResult result;
  result.algorithm = "linear";
  result.termination = Termination::kLinearSolve;
  NormalEquations ne(p);
  std::vector<cplx> z;
  p.to_z(*x, &z);
  Eigen::VectorXd g;
  ne.assemble(z, &g);
  Cholesky llt;
  llt.compute(ne.jtj());
  if (llt.info() != Eigen::Success)
    return SolverFailed("the linear system is singular (the boundary conditions leave the map undetermined)");
  // Solve, then two rounds of iterative refinement against the exact normal equations.
  for (int round = 0; round < 3; ++round) {
    if (round > 0) {
      p.to_z(*x, &z);
      ne.assemble(z, &g);
    }
    const Eigen::VectorXd dx = llt.solve(-g);
    if (!dx.allFinite()) return SolverFailed("the linear solve produced non-finite values");
    *x += dx;
  }
  // The normal equations H x + b = g(x) = 0 must hold at the solution, relative to the size of
  // their terms; otherwise the system was numerically singular.
  p.to_z(*x, &z);
  ne.assemble(z, &g);
  const Eigen::VectorXd hx = ne.jtj().selfadjointView<Eigen::Upper>() * *x;
  const double rel = g.norm() / std::max(hx.norm() + (g - hx).norm(), 1e-300);
  if (!(rel <= 1e-6))
    return SolverFailed("the linear system is numerically singular (relative residual of the normal equations " +
                        std::to_string(rel) + ")");
  result.iterations = 1;
  result.records.push_back({1, p.total_energy(z), 1.0, 0.0});
  return result;
}

// Solves (J^T J + lambda D) dx = -g. The factorisation of an earlier iterate's matrix is kept
// and used as the preconditioner of conjugate gradients: J^T J changes little between
// Gauss-Newton steps (H, the dominant term, is quadratic), so a few CG steps replace a new
// factorisation. The matrix is refactorised (numeric phase only) when CG stalls.
constexpr int kBlockedSteps = 8;

class DampedSolver {
 public:
  DampedSolver(SpMat* H, const std::vector<int>& diag_pos) : H_(*H), diag_pos_(diag_pos) {
    llt_.analyzePattern(H_);
  }

  bool solve(const Eigen::VectorXd& D, double lambda, const Eigen::VectorXd& g, Eigen::VectorXd* dx) {
    auto apply = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return H_.selfadjointView<Eigen::Upper>() * v + lambda * D.cwiseProduct(v);
    };
    if (factored_) {
      // Preconditioned CG, warm-started at zero, relative residual 1e-8.
      Eigen::VectorXd x = Eigen::VectorXd::Zero(g.size()), r = -g, z = llt_.solve(r), p = z;
      double rz = r.dot(z);
      const double r0 = r.norm();
      for (int k = 0; k < kMaxCg; ++k) {
        const Eigen::VectorXd Ap = apply(p);
        const double pAp = p.dot(Ap);
        if (!(pAp > 0)) break;
        const double a = rz / pAp;
        x += a * p;
        r -= a * Ap;
        if (r.norm() <= 1e-8 * r0) {
          *dx = x;
          ++cg_solves_;
          return true;
        }
        if (k == 4 && r.norm() > 1e-3 * r0) break;  // too slow to beat a fresh factorisation
        z = llt_.solve(r);
        const double rz_new = r.dot(z);
        p = z + (rz_new / rz) * p;
        rz = rz_new;
      }
    }
    for (std::size_t d = 0; d < diag_pos_.size(); ++d) H_.valuePtr()[diag_pos_[d]] += lambda * D[d];
    llt_.factorize(H_);
    for (std::size_t d = 0; d < diag_pos_.size(); ++d) H_.valuePtr()[diag_pos_[d]] -= lambda * D[d];
    ++factorizations_;
    factored_ = llt_.info() == Eigen::Success;
    if (!factored_) return false;
    *dx = llt_.solve(-g);
    return dx->allFinite();
  }
  int factorizations() const { return factorizations_; }

 private:
  static constexpr int kMaxCg = 12;
  SpMat& H_;
  const std::vector<int>& diag_pos_;
  Cholesky llt_;
  bool factored_ = false;
  int factorizations_ = 0, cg_solves_ = 0;
};

StatusOr<MinimizeResult> solve_levenberg_marquardt(const LeastSquaresProblem& p, Eigen::VectorXd* x,
                                                   const MinimizeOptions& opt, const ProgressCallback& progress) {
  const auto t0 = Clock::now();
  MinimizeResult result;
  result.algorithm = "gauss_newton";
  NormalEquations ne(p);
  std::vector<cplx> z, dz, z_new;
  p.to_z(*x, &z);
  const bool barrier = opt.prevent_flips && !p.flip_triangles.empty() && count_flips(p, z) == 0;
  Eigen::VectorXd g, D(p.num_dofs), dx;
  double energy = ne.assemble(z, &g);
  SpMat& H = ne.jtj();
  DampedSolver solver(&H, ne.diagonal());
  double lambda = 1e-6, nu = 2;
  bool fresh = true;  // H and g belong to the current x
  int blocked = 0;    // consecutive steps cut short by the flip barrier that barely lower E
  result.termination = Termination::kMaxIterations;
  for (int it = 1; it <= opt.max_iterations; ++it) {
    if (!fresh) {
      energy = ne.assemble(z, &g);
      fresh = true;
    }
    if (energy <= 1e-30) {
      result.termination = Termination::kConverged;
      break;
    }
    // Marquardt scaling by the diagonal, floored so that no variable is left undamped.
    double max_diag = 0;
    for (int d = 0; d < p.num_dofs; ++d) max_diag = std::max(max_diag, H.valuePtr()[ne.diagonal()[d]]);
    for (int d = 0; d < p.num_dofs; ++d) D[d] = std::max(H.valuePtr()[ne.diagonal()[d]], 1e-12 * max_diag);
    bool accepted = false;
    double alpha = 1, e_new = energy;
    while (!accepted) {
      if (solver.solve(D, lambda, g, &dx)) {
        alpha = 1;
        if (barrier) {
          step_to_dz(p, dx, &dz);
          alpha = flip_free_step(p, z, dz);
        }
        Eigen::VectorXd x_new = *x + alpha * dx;
        p.to_z(x_new, &z_new);
        // Keep the boundary simple: halve the step while it makes the boundary cross itself.
        for (int tries = 0; !p.boundary_loop.empty() && tries < 30 &&
                            polyline_self_intersects(z_new, p.boundary_loop); ++tries) {
          alpha *= 0.5;
          x_new = *x + alpha * dx;
          p.to_z(x_new, &z_new);
        }
        e_new = p.total_energy(z_new);
        const double hd = dx.dot(H.selfadjointView<Eigen::Upper>() * dx);
        const double predicted = -(2 * alpha * g.dot(dx) + alpha * alpha * hd);
        const double rho = predicted > 0 ? (energy - e_new) / predicted : -1;
        if (e_new < energy && rho > 0) {
          accepted = true;
          *x = x_new;
          z.swap(z_new);
          lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2 * rho - 1, 3));
          if (alpha < 1) lambda *= 4;  // blocked by the flip barrier: take shorter, bending steps
          lambda = std::max(lambda, 1e-15);
          nu = 2;
          break;
        }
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
    const double decrease = energy - e_new;
    fresh = false;
    if (progress && !progress({Stage::kSolving, it, e_new})) {
      result.termination = Termination::kCancelled;
      break;
    }
    energy = e_new;
    // Converged: an unblocked step that barely lowers E, or that barely moves the layout.
    const double moved = alpha * dx.lpNorm<Eigen::Infinity>() / std::max(x->lpNorm<Eigen::Infinity>(), 1e-300);
    if (alpha == 1 && (decrease <= opt.tolerance * (energy + decrease) || moved <= 1e-2 * opt.tolerance)) {
      result.termination = Termination::kConverged;
      break;
    }
    // Pressing against the flip barrier: the minimum of E lies beyond a fold. Stop once the
    // barrier has cut kBlockedSteps steps in a row that each lowered E by less than 0.1%.
    blocked = (alpha < 1 && decrease <= 1e-3 * (energy + decrease)) ? blocked + 1 : 0;
    if (blocked >= kBlockedSteps) {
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

// L-BFGS with exact gradients (paper §4.1), Armijo backtracking, flip-bounded steps.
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

}  // namespace

// Energy blocks for the weights in `w` (zero weights add nothing).
void add_energy_blocks(const ConformalStructure& cs, const EnergyWeights& w,
                       const std::function<bool(int)>& is_fixed, LeastSquaresProblem* p) {
  p->num_unknowns = cs.num_unknowns();
  const double a = cs.mean_face_area, l = cs.mean_edge_length, lb = cs.mean_boundary_edge_length;
  p->scale[kTermConformal] = w.conformal / a;
  p->scale[kTermCircle] = w.circle;
  p->scale[kTermBoundaryLength] = w.boundary_length / std::pow(lb, 4);
  p->scale[kTermEdgeLength] = w.edge_length / std::pow(l, 4);
  p->scale[kTermArea] = w.area / (a * a);
  p->scale[kTermBoundaryAngle] = w.boundary_angle / a;
  auto linear = [&](const LinearResidual& r, Term term) {
    Block b;
    b.type = BlockType::kLinear;
    b.term = term;
    b.nz = static_cast<std::uint8_t>(r.n);
    for (int k = 0; k < r.n; ++k) { b.var[k] = r.var[k]; b.coef[k] = r.coef[k]; }
    p->blocks.push_back(b);
  };
  if (w.conformal > 0)
    for (const auto& r : cs.conformal) linear(r, kTermConformal);
  if (w.boundary_angle > 0)
    for (const auto& r : cs.boundary_angles) linear(r, kTermBoundaryAngle);
  if (w.area > 0)
    for (const auto& t : cs.area_triangles) {
      Block b;
      b.type = BlockType::kArea;
      b.term = kTermArea;
      b.nz = 3;
      b.var = {t.i, t.j, t.k, 0};
      b.target = t.doubled_area;
      p->blocks.push_back(b);
    }
  if (w.circle > 0)
    for (int v : cs.circle_vertices) {
      if (is_fixed(v)) continue;  // C sums over the boundary vertices that are not fixed
      Block b;
      b.type = BlockType::kCircle;
      b.term = kTermCircle;
      b.nz = 1;
      b.var[0] = v;
      p->blocks.push_back(b);
    }
  auto lengths = [&](const std::vector<LengthEdge>& edges, Term term) {
    for (const auto& e : edges) {
      Block b;
      b.type = BlockType::kLength;
      b.term = term;
      b.nz = 2;
      b.var = {e.i, e.j, 0, 0};
      b.target = e.length_sq;
      p->blocks.push_back(b);
    }
  };
  if (w.boundary_length > 0) lengths(cs.boundary_edges, kTermBoundaryLength);
  if (w.edge_length > 0) lengths(cs.all_edges, kTermEdgeLength);
}

bool LeastSquaresProblem::is_linear() const {
  for (const Block& b : blocks)
    if (b.type != BlockType::kLinear && scale[b.term] != 0) return false;
  return true;
}

void LeastSquaresProblem::to_z(const Eigen::VectorXd& x, std::vector<cplx>* z) const {
  z->resize(num_unknowns);
  for (int u = 0; u < num_unknowns; ++u) {
    double c[2];
    for (int d = 0; d < 2; ++d) {
      const CoordMap& m = coords[2 * u + d];
      c[d] = m.constant;
      for (int t = 0; t < m.n; ++t) c[d] += m.w[t] * x[m.dof[t]];
    }
    (*z)[u] = cplx(c[0], c[1]);
  }
}

EnergyBreakdown LeastSquaresProblem::energy(const std::vector<cplx>& z) const {
  std::array<double, kNumTerms> e{};
  for (const Block& b : blocks) e[b.term] += block_energy(b, z);
  EnergyBreakdown out;
  out.conformal = scale[kTermConformal] * e[kTermConformal];
  out.circle = scale[kTermCircle] * e[kTermCircle];
  out.boundary_length = scale[kTermBoundaryLength] * e[kTermBoundaryLength];
  out.edge_length = scale[kTermEdgeLength] * e[kTermEdgeLength];
  out.area = scale[kTermArea] * e[kTermArea];
  out.boundary_angle = scale[kTermBoundaryAngle] * e[kTermBoundaryAngle];
  out.total = out.conformal + out.circle + out.boundary_length + out.edge_length + out.area + out.boundary_angle +
              scale[kTermBarrier] * e[kTermBarrier];
  return out;
}

double LeastSquaresProblem::total_energy(const std::vector<cplx>& z) const {
  double e = 0;
  for (const Block& b : blocks) e += scale[b.term] * block_energy(b, z);
  return e;
}

double energy_and_gradient(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* grad) {
  grad->setZero(p.num_dofs);
  double e = 0, r[2], g[2][8];
  for (const Block& b : p.blocks) {
    const int rows = eval_block(b, z, r, g);
    const double s = p.scale[b.term];
    for (int row = 0; row < rows; ++row) {
      e += s * r[row] * r[row];
      for (int c = 0; c < 2 * b.nz; ++c) {
        const CoordMap& cm = p.coords[2 * b.var[c / 2] + (c & 1)];
        for (int t = 0; t < cm.n; ++t) (*grad)[cm.dof[t]] += 2 * s * r[row] * g[row][c] * cm.w[t];
      }
    }
  }
  return e;
}

void residuals_and_jacobian(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::VectorXd* res,
                            Eigen::SparseMatrix<double>* jac) {
  std::vector<double> rv;
  std::vector<Eigen::Triplet<double>> trip;
  double r[2], g[2][8];
  for (const Block& b : p.blocks) {
    const int rows = eval_block(b, z, r, g);
    const double s = std::sqrt(p.scale[b.term]);
    for (int row = 0; row < rows; ++row) {
      const int ri = static_cast<int>(rv.size());
      rv.push_back(s * r[row]);
      for (int c = 0; c < 2 * b.nz; ++c) {
        const CoordMap& cm = p.coords[2 * b.var[c / 2] + (c & 1)];
        for (int t = 0; t < cm.n; ++t) trip.emplace_back(ri, cm.dof[t], s * g[row][c] * cm.w[t]);
      }
    }
  }
  *res = Eigen::Map<Eigen::VectorXd>(rv.data(), static_cast<Eigen::Index>(rv.size()));
  jac->resize(static_cast<Eigen::Index>(rv.size()), p.num_dofs);
  jac->setFromTriplets(trip.begin(), trip.end());
}

double normal_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad) {
  NormalEquations ne(p);
  const double e = ne.assemble(z, grad);
  *jtj = ne.jtj();
  return e;
}

bool polyline_self_intersects(const std::vector<cplx>& z, const std::vector<int>& loop) {
  // Uniform grid over the segments' bounding boxes; exact orientation tests per candidate pair.
  const int n = static_cast<int>(loop.size());
  if (n < 4) return false;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int v : loop) {
    x0 = std::min(x0, z[v].real()); x1 = std::max(x1, z[v].real());
    y0 = std::min(y0, z[v].imag()); y1 = std::max(y1, z[v].imag());
  }
  const int g = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(n))));
  const double sx = (x1 - x0) / g + 1e-300, sy = (y1 - y0) / g + 1e-300;
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(g) * g);
  auto cell = [&](double v, double lo, double s) { return std::clamp(static_cast<int>((v - lo) / s), 0, g - 1); };
  for (int k = 0; k < n; ++k) {
    const cplx a = z[loop[k]], b = z[loop[(k + 1) % n]];
    const int cx0 = cell(std::min(a.real(), b.real()), x0, sx), cx1 = cell(std::max(a.real(), b.real()), x0, sx);
    const int cy0 = cell(std::min(a.imag(), b.imag()), y0, sy), cy1 = cell(std::max(a.imag(), b.imag()), y0, sy);
    for (int cx = cx0; cx <= cx1; ++cx)
      for (int cy = cy0; cy <= cy1; ++cy) cells[static_cast<std::size_t>(cx) * g + cy].push_back(k);
  }
  auto orient = [](cplx a, cplx b, cplx c) { return cross(b - a, c - a); };
  for (const auto& c : cells)
    for (std::size_t s = 0; s < c.size(); ++s)
      for (std::size_t t = s + 1; t < c.size(); ++t) {
        const int i = c[s], j = c[t];
        if (std::abs(i - j) <= 1 || std::abs(i - j) == n - 1) continue;  // neighbours share a vertex
        const cplx a = z[loop[i]], b = z[loop[(i + 1) % n]], p = z[loop[j]], q = z[loop[(j + 1) % n]];
        const double d1 = orient(a, b, p), d2 = orient(a, b, q), d3 = orient(p, q, a), d4 = orient(p, q, b);
        if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0) return true;
      }
  return false;
}

int count_flips(const LeastSquaresProblem& p, const std::vector<cplx>& z) {
  int n = 0;
  for (const auto& t : p.flip_triangles) n += cross(z[t[1]] - z[t[0]], z[t[2]] - z[t[0]]) <= 0;
  return n;
}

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
