// J^T J assembled straight into a fixed upper-triangular pattern over the free variables
// (the Gauss-Newton normal equations; with `newton`, half the exact Hessian of E), from the
// residual types of energy/residuals.h.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "energy/residuals.h"
#include "minimize/solvers.h"

namespace unfold::internal {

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
      const int rows = eval_block(p_, b, z, r, g);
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

// J^T J (upper triangle) and J^T r as the Gauss-Newton solver assembles them; returns E.
double normal_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad);

// Half the exact Hessian of E, J^T J plus the second-order term of the quadratic residuals
// (A, C, L, L': sum of s r nabla^2 r), as the solver's full Newton steps assemble it.
double newton_equations(const LeastSquaresProblem& p, const std::vector<cplx>& z, Eigen::SparseMatrix<double>* jtj,
                        Eigen::VectorXd* grad);

}  // namespace unfold::internal
