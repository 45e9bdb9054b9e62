// The complex preconditioner of the Gauss-Newton solves: the complex-linear part of J^T J as
// a Hermitian matrix over one complex variable per unknown, factorised by CHOLMOD.
#pragma once

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <memory>
#include <vector>

#include "energy/residuals.h"
#include "minimize/cholmod_settings.h"
#include "minimize/solvers.h"
#include "minimize/two_level_preconditioner.h"
#include "trace.h"

namespace unfold::internal {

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

  // two_level: factorise only the primal coarse matrix (TwoLevelPreconditioner), where the
  // problem has dual points (LeastSquaresProblem::dual_prediction).
  explicit ComplexPreconditioner(const LeastSquaresProblem& p, bool two_level = false) : p_(p) {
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
      const CoordMap& m =
          p.coords[2 * u].n >= p.coords[2 * u + 1].n ? p.coords[2 * u] : p.coords[2 * u + 1];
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
        if (mx.w[t] != my.w[t] || cdof_of_real[mx.dof[t]] < 0 ||
            cdof_of_real[mx.dof[t]] != cdof_of_real[my.dof[t]])
          exact_ = false;
    }
    build_pattern();
    if (two_level && !p.dual_prediction.empty()) {
      build_two_level();
      if (two_level_) {
        if (trace_enabled())
          std::fprintf(stderr, "[unfold] two-level n %d coarse %d\n", m_,
                       two_level_->coarse_size());
        return;
      }
    }
    configure_cholmod(&llt_.cholmod());
    TraceTimer t("complex analyze");
    llt_.analyzePattern(M_);
    if (trace_enabled())
      std::fprintf(stderr, "[unfold] complex n %d nnz(L) %.0f flops %.3g\n", m_, llt_.cholmod().lnz,
                   llt_.cholmod().fl);
  }

  // Assembles the complex-linear part of J^T J + lambda D at z and factorises it.
  // With `newton`, the Hermitian second-order term of the quadratic residuals is added
  // (for_each_hermitian_second_derivative): the Hermitian part of half the exact Hessian.
  bool factorize(const std::vector<cplx>& z, double lambda, const Eigen::VectorXd& D,
                 bool newton = false) {
    TraceTimer t("complex factorize");
    assemble(z, lambda, D, newton);
    if (two_level_) return two_level_->factorize(M_);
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
                          const double(*J)[8][2], int nd) {
      if (newton && has_second_derivatives(b.type)) {
        for (int a = 0; a < nd; ++a) std::fill(ml[a], ml[a] + nd, std::complex<double>(0));
        const double sr = 2 * s * r[0];  // dx^T (s r nabla^2 r) dx = 2 s r dz^H M dz
        for_each_hermitian_second_derivative(b, [&](int k, int l, std::complex<double> m) {
          const CMap &ck = cmap_[b.var[k]], &cl = cmap_[b.var[l]];
          for (int q = 0; q < ck.n; ++q)
            for (int q2 = 0; q2 < cl.n; ++q2)
              ml[local_index_[map_begin_[bi] + 2 * k + q]]
                [local_index_[map_begin_[bi] + 2 * l + q2]] += sr * ck.w[q] * cl.w[q2] * m;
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
  bool two_level() const { return two_level_ != nullptr; }
  // For tests: the two-level preconditioner, null without one.
  const TwoLevelPreconditioner* two_level_preconditioner() const { return two_level_.get(); }

  // The real J^T J (with `newton` also the second-order term, as NormalEquations::assemble) on
  // this pattern: a 2x2 block (x, y rows and columns) per entry of M. CG multiplies by it
  // (apply_real), so the real pattern of J^T J is not built (face.obj: its 103k-dof pattern
  // cost more than all the products). Fills E's gradient and the diagonal; returns E.
  double assemble_real(const std::vector<cplx>& z, bool newton, Eigen::VectorXd* grad,
                       Eigen::VectorXd* diag) {
    R_.assign(4 * static_cast<std::size_t>(M_.nonZeros()), 0.0);
    grad->setZero(p_.num_dofs);
    double energy = 0;
    for_each_block(z, [&](std::size_t bi, const Block& b, double s, int rows, const double* r,
                          const double(*J)[8][2], int nd) {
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
              R_[4 * static_cast<std::size_t>(bpos[idx]) + 2 * e1 + e2] +=
                  sr * v * m1.w[q1] * m2.w[q2];
            }
        });
      }
    });
    diag->setZero(p_.num_dofs);
    for (int k = 0; k < m_; ++k)
      for (int d = 0; d < 2; ++d)
        if (real_of_[k][d] >= 0)
          (*diag)[real_of_[k][d]] = R_[4 * static_cast<std::size_t>(diag_[k]) + 3 * d];
    return energy;
  }

  // (the matrix of assemble_real) v, over the real dofs.
  Eigen::VectorXd apply_real(const Eigen::VectorXd& v) const {
    std::vector<double> vin(2 * static_cast<std::size_t>(m_)),
        vout(2 * static_cast<std::size_t>(m_), 0.0);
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

  // M^{-1} rho over the complex variables (exact with the full factorisation, the two-level
  // cycle's approximation else), after factorize().
  Eigen::VectorXcd solve_complex(const Eigen::VectorXcd& rho) const {
    return two_level_ ? two_level_->solve(rho) : Eigen::VectorXcd(llt_.solve(rho));
  }

  // Approximates (J^T J + lambda D)^{-1} r.
  Eigen::VectorXd solve(const Eigen::VectorXd& r) const {
    Eigen::VectorXcd rho(m_);
    for (int k = 0; k < m_; ++k)
      rho[k] = std::complex<double>(real_of_[k][0] >= 0 ? r[real_of_[k][0]] : 0.0,
                                    real_of_[k][1] >= 0 ? r[real_of_[k][1]] : 0.0);
    const Eigen::VectorXcd zeta = solve_complex(rho);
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
      const int rows = eval_block(p_, b, z, r, g);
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

  // The coarse space of the two-level preconditioner: the primal unknowns' complex variables,
  // each dual one following its prediction (through the variables of the predicting unknowns).
  void build_two_level() {
    const int nu = p_.num_unknowns;
    std::vector<char> dual(m_, 0);
    std::vector<int> coarse(m_, -1);
    int nc = 0;
    for (int u = 0; u < nu; ++u) {
      if (p_.dual_prediction[u].n > 0) continue;
      for (int q = 0; q < cmap_[u].n; ++q)
        if (coarse[cmap_[u].dof[q]] < 0) coarse[cmap_[u].dof[q]] = nc++;
    }
    std::vector<Eigen::Triplet<double>> t;
    for (int k = 0; k < m_; ++k)
      if (coarse[k] >= 0) t.emplace_back(k, coarse[k], 1.0);
    for (int u = 0; u < nu; ++u) {
      const auto& d = p_.dual_prediction[u];
      if (d.n == 0) continue;
      const CMap& c = cmap_[u];
      if (c.n != 1 || c.w[0] != 1.0) continue;  // only dual points with an own complex variable
      const int k = c.dof[0];
      if (coarse[k] >= 0) return;  // also a primal variable: not the dual structure's layout
      dual[k] = 1;
      for (int a = 0; a < d.n; ++a) {
        const CMap& ca = cmap_[d.var[a]];
        for (int q = 0; q < ca.n; ++q)
          if (coarse[ca.dof[q]] >= 0) t.emplace_back(k, coarse[ca.dof[q]], d.w[a] * ca.w[q]);
      }
    }
    for (int k = 0; k < m_; ++k)
      if (coarse[k] < 0 && !dual[k]) return;  // a variable neither primal nor dual
    Eigen::SparseMatrix<double> q(m_, nc);
    q.setFromTriplets(t.begin(), t.end());
    // The pairs of coarse variables the coarse matrix keeps: those predicting one dual point
    // (the corners of a face, the ends of a boundary edge): the mesh's edges.
    std::vector<std::pair<int, int>> keep;
    for (int u = 0; u < nu; ++u) {
      const auto& d = p_.dual_prediction[u];
      std::vector<int> c;
      for (int a = 0; a < d.n; ++a)
        for (int q2 = 0; q2 < cmap_[d.var[a]].n; ++q2)
          if (coarse[cmap_[d.var[a]].dof[q2]] >= 0) c.push_back(coarse[cmap_[d.var[a]].dof[q2]]);
      for (std::size_t a = 0; a < c.size(); ++a)
        for (std::size_t b2 = 0; b2 < c.size(); ++b2)
          if (c[a] < c[b2]) keep.emplace_back(c[a], c[b2]);
    }
    std::sort(keep.begin(), keep.end());
    keep.erase(std::unique(keep.begin(), keep.end()), keep.end());
    TwoLevelPreconditioner::Options o;
    two_level_ =
        std::make_unique<TwoLevelPreconditioner>(std::move(q), std::move(dual), std::move(keep), o);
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
          local_index_.push_back(
              t < cmap_[b.var[k]].n
                  ? static_cast<std::int8_t>(
                        std::lower_bound(local.begin(), local.end(), cmap_[b.var[k]].dof[t]) -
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
    M_ = Eigen::Map<const CSpMat>(m_, m_, static_cast<Eigen::Index>(inner.size()), outer.data(),
                                  inner.data(), values.data());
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
  std::vector<std::array<int, 2>>
      real_of_;             // complex variable -> its real variables (x, y), -1: none
  std::vector<CMap> cmap_;  // unknown -> complex variables
  std::vector<int> local_begin_, dofs_, map_begin_, pos_begin_, pos_, diag_;
  std::vector<std::int8_t> local_index_;
  CSpMat M_;
  std::vector<double> R_;  // assemble_real: 2x2 real blocks, row-major, one per entry of M_
  Eigen::CholmodSupernodalLLT<CSpMat, Eigen::Upper> llt_;
  std::unique_ptr<TwoLevelPreconditioner> two_level_;
};

// The Hermitian matrix M of the complex preconditioner at z (Gauss-Newton, or with `newton`
// the second-order term too), dense, over its complex variables; (*real_of)[k]: the real dofs
// (x, y) of variable k, -1 for none. dz^H M dz is the rotation-invariant part of the real
// quadratic form: (q(dz) + q(i dz)) / 2. For tests, on small problems.
Eigen::MatrixXcd complex_normal_matrix(const LeastSquaresProblem& p, const std::vector<cplx>& z,
                                       bool newton, std::vector<std::array<int, 2>>* real_of);

// The real model (J^T J, with `newton` the second-order term) as the Gauss-Newton solver keeps it
// while the complex preconditioner serves: 2x2 blocks on the complex pattern. E, its gradient
// (J^T r), the diagonal and the dense matrix (products with unit vectors). For tests, on small
// problems: it must equal normal_equations / newton_equations.
double complex_pattern_model(const LeastSquaresProblem& p, const std::vector<cplx>& z, bool newton,
                             Eigen::VectorXd* grad, Eigen::VectorXd* diag, Eigen::MatrixXd* dense);

}  // namespace unfold::internal
