// Sparse nonlinear least squares for the energies of method.md §5, as §6 suggests:
// Gauss-Newton / Levenberg-Marquardt on J^T J with CHOLMOD's supernodal Cholesky (symbolic
// analysis once, numeric factorisation per iteration), L-BFGS with exact gradients (the paper's
// minimiser), and an exact solve for linear problems (H with fixed boundary or the Proposition 1
// constraints). A flip barrier limits every step so no UV triangle changes orientation
// (the step bound of Smith & Schaefer 2015), starting from a flip-free layout.
#include "minimize/least_squares.h"
#include "trace.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>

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

// The blocks whose residual is a quadratic polynomial of z (A, C, L, L'): their second
// derivatives are constant, so the exact Hessian of E is J^T J plus sum_rows s r nabla^2 r
// (full Newton), where Gauss-Newton keeps only J^T J. Each visits the non-zero entries of
// nabla^2 r over the block's real coordinates, upper and lower alike: f(c1, c2, value).
template <typename F>
void for_each_second_derivative(const Block& b, const F& f) {
  switch (b.type) {
    case BlockType::kArea:
      // r = cross(z1 - z0, z2 - z0) - t: 1/2 dz^T nabla^2 r dz = sum over the cyclic pairs
      // (k, l) of cross(dz_k, dz_l) = dx_k dy_l - dy_k dx_l.
      for (int k = 0; k < 3; ++k) {
        const int l = (k + 1) % 3;
        f(2 * k, 2 * l + 1, 1.0);
        f(2 * l + 1, 2 * k, 1.0);
        f(2 * k + 1, 2 * l, -1.0);
        f(2 * l, 2 * k + 1, -1.0);
      }
      break;
    case BlockType::kCircle:  // |z0|^2 - 1
      f(0, 0, 2.0);
      f(1, 1, 2.0);
      break;
    case BlockType::kLength:  // |z0 - z1|^2 - t
      for (int d = 0; d < 2; ++d) {
        f(d, d, 2.0);
        f(2 + d, 2 + d, 2.0);
        f(d, 2 + d, -2.0);
        f(2 + d, d, -2.0);
      }
      break;
    case BlockType::kLinear:   // no second derivatives
    case BlockType::kBarrier:  // not a polynomial: Gauss-Newton only
      break;
  }
}

// The same second-order term as a Hermitian form over the block's complex unknowns:
// 1/2 dx^T nabla^2 r dx = dz^H M dz, f(k, l, M_kl) for every non-zero entry (both triangles).
template <typename F>
void for_each_hermitian_second_derivative(const Block& b, const F& f) {
  using C = std::complex<double>;
  switch (b.type) {
    case BlockType::kArea:
      // cross(a, b) = Im(conj(a) b) = conj(a) (-i/2) b + conj(b) (i/2) a.
      for (int k = 0; k < 3; ++k) {
        const int l = (k + 1) % 3;
        f(k, l, C(0, -0.5));
        f(l, k, C(0, 0.5));
      }
      break;
    case BlockType::kCircle:
      f(0, 0, C(1, 0));
      break;
    case BlockType::kLength:
      f(0, 0, C(1, 0));
      f(1, 1, C(1, 0));
      f(0, 1, C(-1, 0));
      f(1, 0, C(-1, 0));
      break;
    case BlockType::kLinear:
    case BlockType::kBarrier:
      break;
  }
}

bool has_second_derivatives(BlockType t) {
  return t == BlockType::kArea || t == BlockType::kCircle || t == BlockType::kLength;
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

  // Fills jtj_ values, grad (J^T r) and returns the energy sum of scale * r^2. With `newton`,
  // jtj_ is half the exact Hessian of E: J^T J plus the second-order term of the quadratic
  // residuals (for_each_second_derivative).
  double assemble(const std::vector<cplx>& z, Eigen::VectorXd* grad, bool newton = false) {
    std::fill(jtj_.valuePtr(), jtj_.valuePtr() + jtj_.nonZeros(), 0.0);
    grad->setZero(p_.num_dofs);
    double energy = 0, r[2], g[2][8], jl[2][16], hl[16][16];
    for (std::size_t bi = 0; bi < p_.blocks.size(); ++bi) {
      const Block& b = p_.blocks[bi];
      const int rows = eval_block(b, z, r, g);
      const double s = std::sqrt(p_.scale[b.term]);
      const int d0 = dof_begin_[bi], nd = dof_begin_[bi + 1] - d0;
      const bool second = newton && has_second_derivatives(b.type);
      if (second) {
        // scale * r * nabla^2 r mapped onto the block's dofs (r: unscaled here).
        for (int a = 0; a < nd; ++a) std::fill(hl[a], hl[a] + nd, 0.0);
        const double sr = p_.scale[b.term] * r[0];
        for_each_second_derivative(b, [&](int c1, int c2, double v) {
          const int s1 = coord_begin_[bi] + 2 * c1, s2 = coord_begin_[bi] + 2 * c2;
          for (int t1 = 0; t1 < 2; ++t1) {
            if (coord_local_[s1 + t1] < 0) continue;
            for (int t2 = 0; t2 < 2; ++t2)
              if (coord_local_[s2 + t2] >= 0)
                hl[coord_local_[s1 + t1]][coord_local_[s2 + t2]] += sr * v * coord_w_[s1 + t1] * coord_w_[s2 + t2];
          }
        });
      }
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
          double v = second ? hl[a][c] : 0.0;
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
    // by column: the blocks touching dof c (a CSR of dof -> blocks) give column c's rows,
    // deduplicated with a marker array; then each block pair's value slot.
    const int n = p_.num_dofs;
    const int nb = static_cast<int>(blocks.size());
    std::vector<int> touch_begin(n + 1, 0);
    for (int d : dofs_) ++touch_begin[d + 1];
    for (int d = 0; d < n; ++d) touch_begin[d + 1] += touch_begin[d];
    std::vector<int> touch(dofs_.size()), fill(touch_begin.begin(), touch_begin.end() - 1);
    for (int bi = 0; bi < nb; ++bi)
      for (int a = dof_begin_[bi]; a < dof_begin_[bi + 1]; ++a) touch[fill[dofs_[a]]++] = bi;
    std::vector<int> outer(n + 1, 0), inner, marker(n, -1);
    inner.reserve(static_cast<std::size_t>(n) * 12);
    for (int col = 0; col < n; ++col) {
      const std::size_t first = inner.size();
      inner.push_back(col);
      marker[col] = col;
      for (int t = touch_begin[col]; t < touch_begin[col + 1]; ++t) {
        const int bi = touch[t];
        for (int a = dof_begin_[bi]; a < dof_begin_[bi + 1]; ++a) {
          const int row = dofs_[a];
          if (row >= col) break;  // a block's dofs are sorted
          if (marker[row] != col) {
            marker[row] = col;
            inner.push_back(row);
          }
        }
      }
      std::sort(inner.begin() + static_cast<std::ptrdiff_t>(first), inner.end());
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
    std::size_t num_pos = 0;
    for (int bi = 0; bi < nb; ++bi) {
      const int nd = dof_begin_[bi + 1] - dof_begin_[bi];
      num_pos += static_cast<std::size_t>(nd) * (nd + 1) / 2;
    }
    pos_.reserve(num_pos);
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

}  // namespace

// CHOLMOD's settings for every factorisation here: no messages (failures are reported through
// info()), and the simplicial or supernodal method by the flops per entry of L (CHOLMOD_AUTO,
// supernodal from 40): the supernodal set-up dominated on small systems (the default preset,
// in one process, best of 50: cat_head 5.50 -> 4.37 ms; camel_b's safeguard stages, best of 5,
// 474 -> 344 ms; snail, woody, grid unchanged). The simplicial factor is turned into LL^T
// (final_ll): CHOLMOD's simplicial LDL^T accepts an indefinite matrix, which the full Newton
// steps must see as a failed factorisation (EnergyGradient.CholmodReportsIndefinite).
void configure_cholmod(cholmod_common_struct* common) {
  common->print = 0;
  common->supernodal = CHOLMOD_AUTO;
  common->final_ll = 1;
}

namespace {

// The complex-linear part of J^T J as a Hermitian matrix over one complex variable per
// unknown: the preconditioner of the Gauss-Newton solves. H and B are complex-linear in z
// (method.md §1: |(z3 - z1) - rho (z2 - z0)|^2), so their part of J^T J is exactly the real
// form of a Hermitian matrix; a real residual row with gradient w_k = dr/dx_k + i dr/dy_k
// contributes its rotation-invariant part w w^H / 2 (the rest, Re((w^H dz)^2) / 2, is left
// out). The complex factorisation has half the entries and half the flops of the real one of
// the same matrix, and CG with it converges in a few steps when H dominates (abf_like: 100 H + A).
class ComplexPreconditioner {
 public:
  using CSpMat = Eigen::SparseMatrix<std::complex<double>>;

  explicit ComplexPreconditioner(const LeastSquaresProblem& p) : p_(p) {
    // A complex variable per unknown with an own real variable (free or partly fixed).
    const int nu = p.num_unknowns;
    std::vector<int> cdof_of_real(p.num_dofs, -1);
    std::vector<int> cdof(nu, -1);
    for (int u = 0; u < nu; ++u)
      for (int d = 0; d < 2; ++d) {
        const CoordMap& m = p.coords[2 * u + d];
        if (m.n == 1 && m.w[0] == 1.0 && m.constant == 0.0) {
          if (cdof[u] < 0) {
            cdof[u] = m_++;
            real_of_.push_back({-1, -1});
          }
          real_of_[cdof[u]][d] = m.dof[0];
          cdof_of_real[m.dof[0]] = cdof[u];
        }
      }
    // Per unknown: its complex variables and weights (tied unknowns: their parents').
    cmap_.resize(nu);
    for (int u = 0; u < nu; ++u) {
      CMap& c = cmap_[u];
      if (cdof[u] >= 0) {
        c.n = 1;
        c.dof[0] = cdof[u];
        c.w[0] = 1;
        continue;
      }
      const CoordMap& m = p.coords[2 * u].n >= p.coords[2 * u + 1].n ? p.coords[2 * u] : p.coords[2 * u + 1];
      for (int t = 0; t < m.n; ++t) {
        if (cdof_of_real[m.dof[t]] < 0) continue;
        c.dof[c.n] = cdof_of_real[m.dof[t]];
        c.w[c.n] = m.w[t];
        ++c.n;
      }
    }
    // Exact (the real form of M is J^T J itself) when every residual is complex-linear and
    // every unknown's two coordinates map alike: both own, both fixed, or tied alike.
    exact_ = true;
    for (const Block& b : p.blocks)
      if (b.type != BlockType::kLinear && p.scale[b.term] != 0) exact_ = false;
    for (int u = 0; u < nu && exact_; ++u) {
      const CoordMap &mx = p.coords[2 * u], &my = p.coords[2 * u + 1];
      if (mx.n != my.n) exact_ = false;
      for (int t = 0; t < mx.n && exact_; ++t)
        if (mx.w[t] != my.w[t] || cdof_of_real[mx.dof[t]] < 0 || cdof_of_real[mx.dof[t]] != cdof_of_real[my.dof[t]])
          exact_ = false;
    }
    build_pattern();
    configure_cholmod(&llt_.cholmod());
    TraceTimer t("complex analyze");
    llt_.analyzePattern(M_);
    if (trace_enabled()) std::fprintf(stderr, "[unfold] complex n %d nnz(L) %.0f flops %.3g\n", m_, llt_.cholmod().lnz, llt_.cholmod().fl);
  }

  // Assembles the complex-linear part of J^T J + lambda D at z and factorises it.
  // With `newton`, the Hermitian second-order term of the quadratic residuals is added
  // (for_each_hermitian_second_derivative): the Hermitian part of half the exact Hessian.
  bool factorize(const std::vector<cplx>& z, double lambda, const Eigen::VectorXd& D, bool newton = false) {
    TraceTimer t("complex factorize");
    assemble(z, lambda, D, newton);
    llt_.factorize(M_);
    return llt_.info() == Eigen::Success;
  }

  // The matrix factorize() factorises (upper triangle), and the real dofs of its variables.
  const CSpMat& matrix() const { return M_; }
  const std::vector<std::array<int, 2>>& real_of() const { return real_of_; }

  void assemble(const std::vector<cplx>& z, double lambda, const Eigen::VectorXd& D, bool newton) {
    std::complex<double>* val = M_.valuePtr();
    std::fill(val, val + M_.nonZeros(), std::complex<double>(0));
    std::complex<double> w[8], ml[8][8];
    for_each_block(z, [&](std::size_t bi, const Block& b, double s, int rows, const double* r,
                          const double (*J)[8][2], int nd) {
      if (newton && has_second_derivatives(b.type)) {
        for (int a = 0; a < nd; ++a) std::fill(ml[a], ml[a] + nd, std::complex<double>(0));
        const double sr = 2 * s * r[0];  // dx^T (s r nabla^2 r) dx = 2 s r dz^H M dz
        for_each_hermitian_second_derivative(b, [&](int k, int l, std::complex<double> m) {
          const CMap &ck = cmap_[b.var[k]], &cl = cmap_[b.var[l]];
          for (int q = 0; q < ck.n; ++q)
            for (int q2 = 0; q2 < cl.n; ++q2)
              ml[local_index_[map_begin_[bi] + 2 * k + q]][local_index_[map_begin_[bi] + 2 * l + q2]] +=
                  sr * ck.w[q] * cl.w[q2] * m;
        });
        const int* pos = &pos_[pos_begin_[bi]];
        for (int a = 0; a < nd; ++a)
          for (int c = a; c < nd; ++c) val[*pos++] += ml[a][c];
      }
      for (int row = 0; row < rows; ++row) {
        for (int a = 0; a < nd; ++a) w[a] = std::complex<double>(J[row][a][0], J[row][a][1]);
        const int* pos = &pos_[pos_begin_[bi]];
        for (int a = 0; a < nd; ++a)
          for (int c = a; c < nd; ++c) val[*pos++] += 0.5 * s * w[a] * std::conj(w[c]);
      }
    });
    for (int k = 0; k < m_; ++k) {
      double dsum = 0;
      int count = 0;
      for (int d : real_of_[k])
        if (d >= 0) {
          dsum += D[d];
          ++count;
        }
      val[diag_[k]] += lambda * dsum / std::max(count, 1);
    }
  }

  bool exact() const { return exact_; }

  // The real J^T J (with `newton` also the second-order term, as NormalEquations::assemble) on
  // this pattern: a 2x2 block (x, y rows and columns) per entry of M. CG multiplies by it
  // (apply_real), so the real pattern of J^T J is not built (face.obj: its 103k-dof pattern
  // cost more than all the products). Fills E's gradient and the diagonal; returns E.
  double assemble_real(const std::vector<cplx>& z, bool newton, Eigen::VectorXd* grad, Eigen::VectorXd* diag) {
    R_.assign(4 * static_cast<std::size_t>(M_.nonZeros()), 0.0);
    grad->setZero(p_.num_dofs);
    double energy = 0;
    for_each_block(z, [&](std::size_t bi, const Block& b, double s, int rows, const double* r,
                          const double (*J)[8][2], int nd) {
      const int d0 = local_begin_[bi];
      for (int row = 0; row < rows; ++row) {
        energy += s * r[row] * r[row];
        for (int a = 0; a < nd; ++a)
          for (int d = 0; d < 2; ++d) {
            const int dof = real_of_[dofs_[d0 + a]][d];
            if (dof >= 0) (*grad)[dof] += s * r[row] * J[row][a][d];
          }
      }
      const int* pos = &pos_[pos_begin_[bi]];
      for (int a = 0; a < nd; ++a)
        for (int c = a; c < nd; ++c) {
          double* B = &R_[4 * static_cast<std::size_t>(*pos++)];
          for (int row = 0; row < rows; ++row)
            for (int d1 = 0; d1 < 2; ++d1)
              for (int d2 = 0; d2 < 2; ++d2) B[2 * d1 + d2] += s * J[row][a][d1] * J[row][c][d2];
        }
      if (newton && has_second_derivatives(b.type)) {
        const double sr = s * r[0];
        const int* bpos = &pos_[pos_begin_[bi]];
        for_each_second_derivative(b, [&](int c1, int c2, double v) {
          const int k1 = c1 / 2, k2 = c2 / 2, e1 = c1 & 1, e2 = c2 & 1;
          const CMap &m1 = cmap_[b.var[k1]], &m2 = cmap_[b.var[k2]];
          for (int q1 = 0; q1 < m1.n; ++q1)
            for (int q2 = 0; q2 < m2.n; ++q2) {
              const int a1 = local_index_[map_begin_[bi] + 2 * k1 + q1];
              const int a2 = local_index_[map_begin_[bi] + 2 * k2 + q2];
              if (a1 > a2) continue;  // the mirror entry (c2, c1) fills the upper block
              const int idx = a1 * nd - a1 * (a1 - 1) / 2 + (a2 - a1);
              R_[4 * static_cast<std::size_t>(bpos[idx]) + 2 * e1 + e2] += sr * v * m1.w[q1] * m2.w[q2];
            }
        });
      }
    });
    diag->setZero(p_.num_dofs);
    for (int k = 0; k < m_; ++k)
      for (int d = 0; d < 2; ++d)
        if (real_of_[k][d] >= 0) (*diag)[real_of_[k][d]] = R_[4 * static_cast<std::size_t>(diag_[k]) + 3 * d];
    return energy;
  }

  // (the matrix of assemble_real) v, over the real dofs.
  Eigen::VectorXd apply_real(const Eigen::VectorXd& v) const {
    std::vector<double> vin(2 * static_cast<std::size_t>(m_)), vout(2 * static_cast<std::size_t>(m_), 0.0);
    for (int k = 0; k < m_; ++k)
      for (int d = 0; d < 2; ++d) vin[2 * k + d] = real_of_[k][d] >= 0 ? v[real_of_[k][d]] : 0.0;
    const int* outer = M_.outerIndexPtr();
    const int* inner = M_.innerIndexPtr();
    for (int j = 0; j < m_; ++j) {
      const double vj0 = vin[2 * j], vj1 = vin[2 * j + 1];
      double yj0 = 0, yj1 = 0;
      for (int idx = outer[j]; idx < outer[j + 1]; ++idx) {
        const int i = inner[idx];
        const double* B = &R_[4 * static_cast<std::size_t>(idx)];
        vout[2 * i] += B[0] * vj0 + B[1] * vj1;
        vout[2 * i + 1] += B[2] * vj0 + B[3] * vj1;
        if (i != j) {
          yj0 += B[0] * vin[2 * i] + B[2] * vin[2 * i + 1];
          yj1 += B[1] * vin[2 * i] + B[3] * vin[2 * i + 1];
        }
      }
      vout[2 * j] += yj0;
      vout[2 * j + 1] += yj1;
    }
    Eigen::VectorXd out = Eigen::VectorXd::Zero(v.size());
    for (int k = 0; k < m_; ++k)
      for (int d = 0; d < 2; ++d)
        if (real_of_[k][d] >= 0) out[real_of_[k][d]] = vout[2 * k + d];
    return out;
  }

  // Approximates (J^T J + lambda D)^{-1} r.
  Eigen::VectorXd solve(const Eigen::VectorXd& r) const {
    Eigen::VectorXcd rho(m_);
    for (int k = 0; k < m_; ++k)
      rho[k] = std::complex<double>(real_of_[k][0] >= 0 ? r[real_of_[k][0]] : 0.0,
                                    real_of_[k][1] >= 0 ? r[real_of_[k][1]] : 0.0);
    const Eigen::VectorXcd zeta = llt_.solve(rho);
    Eigen::VectorXd out(r.size());
    for (int k = 0; k < m_; ++k) {
      if (real_of_[k][0] >= 0) out[real_of_[k][0]] = zeta[k].real();
      if (real_of_[k][1] >= 0) out[real_of_[k][1]] = zeta[k].imag();
    }
    return out;
  }

 private:
  struct CMap {
    int n = 0;
    std::array<int, 2> dof{};
    std::array<double, 2> w{};
  };

  // f(bi, block, scale, rows, r, J, nd) for every block with a positive weight, at z: its
  // residual rows r and J[row][a], the gradient of row `row` w.r.t. (Re, Im) of the block's
  // a-th local complex variable (of nd), tied unknowns resolved through their weights.
  template <typename F>
  void for_each_block(const std::vector<cplx>& z, const F& f) const {
    double r[2], g[2][8], J[2][8][2];
    for (std::size_t bi = 0; bi < p_.blocks.size(); ++bi) {
      const Block& b = p_.blocks[bi];
      const double s = p_.scale[b.term];
      if (s == 0) continue;
      const int rows = eval_block(b, z, r, g);
      const int nd = local_begin_[bi + 1] - local_begin_[bi];
      for (int row = 0; row < rows; ++row) {
        for (int a = 0; a < nd; ++a) J[row][a][0] = J[row][a][1] = 0;
        for (int k = 0; k < b.nz; ++k) {
          const CMap& c = cmap_[b.var[k]];
          for (int q = 0; q < c.n; ++q) {
            const int a = local_index_[map_begin_[bi] + 2 * k + q];
            J[row][a][0] += c.w[q] * g[row][2 * k];
            J[row][a][1] += c.w[q] * g[row][2 * k + 1];
          }
        }
      }
      f(bi, b, s, rows, r, J, nd);
    }
  }

  void build_pattern() {
    const auto& blocks = p_.blocks;
    const int nb = static_cast<int>(blocks.size());
    local_begin_.assign(nb + 1, 0);
    map_begin_.assign(nb + 1, 0);
    std::vector<int> local;
    for (int bi = 0; bi < nb; ++bi) {
      const Block& b = blocks[bi];
      local.clear();
      for (int k = 0; k < b.nz; ++k)
        for (int t = 0; t < cmap_[b.var[k]].n; ++t) local.push_back(cmap_[b.var[k]].dof[t]);
      std::sort(local.begin(), local.end());
      local.erase(std::unique(local.begin(), local.end()), local.end());
      dofs_.insert(dofs_.end(), local.begin(), local.end());
      local_begin_[bi + 1] = static_cast<int>(dofs_.size());
      for (int k = 0; k < b.nz; ++k)
        for (int t = 0; t < 2; ++t)
          local_index_.push_back(t < cmap_[b.var[k]].n
                                     ? static_cast<std::int8_t>(std::lower_bound(local.begin(), local.end(),
                                                                                 cmap_[b.var[k]].dof[t]) -
                                                                local.begin())
                                     : std::int8_t{0});
      map_begin_[bi + 1] = static_cast<int>(local_index_.size());
    }
    // Column by column, as NormalEquations::build.
    std::vector<int> touch_begin(m_ + 1, 0);
    for (int d : dofs_) ++touch_begin[d + 1];
    for (int d = 0; d < m_; ++d) touch_begin[d + 1] += touch_begin[d];
    std::vector<int> touch(dofs_.size()), fill(touch_begin.begin(), touch_begin.end() - 1);
    for (int bi = 0; bi < nb; ++bi)
      for (int a = local_begin_[bi]; a < local_begin_[bi + 1]; ++a) touch[fill[dofs_[a]]++] = bi;
    std::vector<int> outer(m_ + 1, 0), inner, marker(m_, -1);
    for (int col = 0; col < m_; ++col) {
      const std::size_t first = inner.size();
      inner.push_back(col);
      marker[col] = col;
      for (int t = touch_begin[col]; t < touch_begin[col + 1]; ++t)
        for (int a = local_begin_[touch[t]]; a < local_begin_[touch[t] + 1]; ++a) {
          const int row = dofs_[a];
          if (row >= col) break;
          if (marker[row] != col) {
            marker[row] = col;
            inner.push_back(row);
          }
        }
      std::sort(inner.begin() + static_cast<std::ptrdiff_t>(first), inner.end());
      outer[col + 1] = static_cast<int>(inner.size());
    }
    std::vector<std::complex<double>> values(inner.size());
    M_ = Eigen::Map<const CSpMat>(m_, m_, static_cast<Eigen::Index>(inner.size()), outer.data(), inner.data(),
                                  values.data());
    M_.makeCompressed();
    auto find = [&](int row, int col) {
      const int* begin = M_.innerIndexPtr() + M_.outerIndexPtr()[col];
      const int* end = M_.innerIndexPtr() + M_.outerIndexPtr()[col + 1];
      return static_cast<int>(std::lower_bound(begin, end, row) - M_.innerIndexPtr());
    };
    // Entry (a, c) of a block, a <= c in local order, is M(row a, column c): upper triangle.
    pos_begin_.assign(nb + 1, 0);
    for (int bi = 0; bi < nb; ++bi) {
      for (int a = local_begin_[bi]; a < local_begin_[bi + 1]; ++a)
        for (int c = a; c < local_begin_[bi + 1]; ++c) pos_.push_back(find(dofs_[a], dofs_[c]));
      pos_begin_[bi + 1] = static_cast<int>(pos_.size());
    }
    diag_.resize(m_);
    for (int k = 0; k < m_; ++k) diag_[k] = find(k, k);
  }

  const LeastSquaresProblem& p_;
  int m_ = 0;
  bool exact_ = false;
  std::vector<std::array<int, 2>> real_of_;  // complex variable -> its real variables (x, y), -1: none
  std::vector<CMap> cmap_;                   // unknown -> complex variables
  std::vector<int> local_begin_, dofs_, map_begin_, pos_begin_, pos_, diag_;
  std::vector<std::int8_t> local_index_;
  CSpMat M_;
  std::vector<double> R_;  // assemble_real: 2x2 real blocks, row-major, one per entry of M_
  Eigen::CholmodSupernodalLLT<CSpMat, Eigen::Upper> llt_;
};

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

// Solves (J^T J + lambda D) dx = -g. The factorisation of an earlier iterate's matrix is kept
// and used as the preconditioner of conjugate gradients: J^T J changes little between
// Gauss-Newton steps (H, the dominant term, is quadratic), so a few CG steps replace a new
// factorisation. The matrix is refactorised (numeric phase only) when CG stalls.
// CG stops at the relative residual set_forcing() asks for: an inexact Newton step, which
// Levenberg-Marquardt's acceptance test still guards (on camel_b's safeguard stages inexact
// steps also end lower than steps solved to 1e-8: E = 8.9e4 against 1.6e5).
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

// Share of trace(J^T J) from the residuals that are not complex-linear (A, C, L, L', the
// barrier) at z: where it is large the complex preconditioner leaves out much of J^T J.
double real_residual_share(const LeastSquaresProblem& p, const std::vector<cplx>& z) {
  double r[2], g[2][8], linear = 0, other = 0;
  for (const Block& b : p.blocks) {
    const double s = p.scale[b.term];
    if (s == 0) continue;
    const int rows = eval_block(b, z, r, g);
    double t = 0;
    for (int row = 0; row < rows; ++row)
      for (int c = 0; c < 2 * b.nz; ++c) t += g[row][c] * g[row][c];
    (b.type == BlockType::kLinear ? linear : other) += s * t;
  }
  return other / std::max(linear + other, 1e-300);
}

class DampedSolver {
 public:
  // z: the start, where the share of the real residuals decides for the complex preconditioner.
  DampedSolver(const LeastSquaresProblem& p, const std::vector<cplx>& z) : p_(p) {
    configure_cholmod(&llt_.cholmod());  // a matrix that is not positive definite is reported by info()
    if (p.num_dofs >= kCompactComplexMinDofs) {
      const double share = real_residual_share(p, z);
      // Boundary vertices per sqrt(triangle): about 2.3 for a round disc of regular triangles.
      const double boundary_ratio =
          p.boundary_vertices > 0 && !p.flip_triangles.empty()
              ? p.boundary_vertices / std::sqrt(static_cast<double>(p.flip_triangles.size()))
              : std::numeric_limits<double>::infinity();
      if (trace_enabled())
        std::fprintf(stderr, "[unfold] real residual share %.4f, boundary ratio %.2f\n", share, boundary_ratio);
      const bool large = p.num_dofs >= kComplexMinDofs && share < kComplexMaxRealShare;
      const bool compact = boundary_ratio <= kCompactBoundaryRatio && share < kCompactComplexMaxRealShare;
      if (large || compact) complex_ = std::make_unique<ComplexPreconditioner>(p);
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

  // At the last evaluate()'s iterate (g its gradient, with its model); `point` numbers the iterates.
  bool solve(int point, const Eigen::VectorXd& D, double lambda, const Eigen::VectorXd& g, Eigen::VectorXd* dx) {
    auto apply_damped = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return apply(v) + lambda * D.cwiseProduct(v);
    };
    if (complex_ && complex_ok_) {
      TraceTimer t("complex cg");
      auto precondition = [&](const Eigen::VectorXd& r) { return complex_->solve(r); };
      // The kept factorisation first (from an earlier iterate), a fresh one if CG is too slow.
      for (int attempt = 0; attempt < 2; ++attempt) {
        if (complex_point_ < 0 || attempt == 1) {
          complex_ok_ = complex_->factorize(z_, lambda, D, eval_newton_);
          complex_point_ = point;
          if (!complex_ok_) break;
        }
        if (pcg(apply_damped, precondition, g, kMaxComplexCg, dx)) return true;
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
      if (trace_enabled()) std::fprintf(stderr, "[unfold] real n %d nnz(L) %.0f flops %.3g ordering %d\n", int(H.rows()), llt_.cholmod().lnz, llt_.cholmod().fl, llt_.cholmod().method[llt_.cholmod().selected].ordering);
      analyzed_ = true;
    }
    if (factored_) {
      TraceTimer t("cg");
      if (pcg(apply_damped, [&](const Eigen::VectorXd& r) -> Eigen::VectorXd { return llt_.solve(r); }, g,
              kMaxCg, dx))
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

  // Preconditioned conjugate gradients from zero. False when it converges too slowly to beat
  // a fresh factorisation.
  template <typename Apply, typename Precondition>
  bool pcg(const Apply& A, const Precondition& M, const Eigen::VectorXd& g, int max_it, Eigen::VectorXd* dx) const {
    const double tol = forcing_;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(g.size()), r = -g, z = M(r), p = z;
    double rz = r.dot(z);
    const double r0 = r.norm();
    double model_decrease = 0;  // of the quadratic model, g^T x + x^T A x / 2, from x = 0
    double previous_step_decrease = 0;
    for (int k = 0; k < max_it; ++k) {
      const Eigen::VectorXd Ap = A(p);
      const double pAp = p.dot(Ap);
      if (!(pAp > 0)) return false;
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
      const double left = ratio < 1 ? step_decrease * ratio / (1 - ratio) : std::numeric_limits<double>::infinity();
      if (rn <= tol * r0 || left <= tol * tol * model_decrease) {
        if (trace_enabled()) std::fprintf(stderr, "[unfold] cg: %d iterations\n", k + 1);
        *dx = x;
        return dx->allFinite();
      }
      if (k == 5 && rn > std::sqrt(tol) * r0) break;  // too slow to beat a fresh factorisation
      z = M(r);
      const double rz_new = r.dot(z);
      p = z + (rz_new / rz) * p;
      rz = rz_new;
    }
    if (trace_enabled()) std::fprintf(stderr, "[unfold] cg: too slow\n");
    return false;
  }

  static constexpr int kComplexMinDofs = 50000;  // below: the real factorisation is faster (measured)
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
  double forcing_ = kMaxForcing;
  const LeastSquaresProblem& p_;
  std::vector<cplx> z_;          // the last evaluate()'s iterate
  bool eval_newton_ = false;     // ... and its model
  Eigen::VectorXd diagonal_;
  std::unique_ptr<NormalEquations> ne_;
  bool ne_fresh_ = false;        // ne_ holds the model at z_
  std::unique_ptr<ComplexPreconditioner> complex_;
  bool complex_ok_ = true;
  int complex_point_ = -1;
  Cholesky llt_;
  bool analyzed_ = false, factored_ = false;
  int factorizations_ = 0;
};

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
      if (solved) {
        alpha = 1;
        if (barrier) {
          step_to_dz(p, dx, &dz);
          alpha = flip_free_step(p, z, dz);
          if (alpha < 1 && solver.forcing() > tight_forcing) {
            // Cut by the flip barrier: the path along the barrier bends with the direction, so
            // it gets the accurate solve of the blocked steps.
            solver.set_forcing(tight_forcing);
            solved = solver.solve(point, D, lambda, g, &dx);
            if (solved) {
              step_to_dz(p, dx, &dz);
              alpha = flip_free_step(p, z, dz);
            }
          }
        }
      }
      if (solved) {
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

double newton_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad) {
  NormalEquations ne(p);
  const double e = ne.assemble(z, grad, true);
  *jtj = ne.jtj();
  return e;
}

Eigen::MatrixXcd complex_normal_matrix(const LeastSquaresProblem& p, const std::vector<cplx>& z, bool newton,
                                       std::vector<std::array<int, 2>>* real_of) {
  ComplexPreconditioner cp(p);
  cp.assemble(z, 0.0, Eigen::VectorXd::Zero(p.num_dofs), newton);
  const Eigen::MatrixXcd upper = Eigen::MatrixXcd(cp.matrix()).triangularView<Eigen::Upper>();
  Eigen::MatrixXcd full = upper + upper.adjoint();
  full.diagonal() = upper.diagonal();
  *real_of = cp.real_of();
  return full;
}

double complex_pattern_model(const LeastSquaresProblem& p, const std::vector<cplx>& z, bool newton,
                             Eigen::VectorXd* grad, Eigen::VectorXd* diag, Eigen::MatrixXd* dense) {
  ComplexPreconditioner cp(p);
  const double e = cp.assemble_real(z, newton, grad, diag);
  dense->resize(p.num_dofs, p.num_dofs);
  for (int k = 0; k < p.num_dofs; ++k) dense->col(k) = cp.apply_real(Eigen::VectorXd::Unit(p.num_dofs, k));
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
