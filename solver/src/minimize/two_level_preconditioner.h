// The two-level preconditioner of the Gauss-Newton solves on the dual structure: an LSCM-sized
// factorisation instead of one of the whole system (vertices, face and boundary dual points).
#pragma once

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <complex>
#include <cstdio>
#include <utility>
#include <vector>

#include "minimize/cholmod_settings.h"
#include "trace.h"

namespace unfold::internal {

// Approximates M^{-1} for the Hermitian positive definite matrix M of the complex preconditioner
// (complex_preconditioner.h) over primal and dual variables, by a symmetric two-level cycle:
//   x  = Gauss-Seidel sweeps over the dual variables (forward),
//   x += Q S^{-1} Q^T (b - M x),    S = Q^T M Q,
//   x += Gauss-Seidel sweeps over the dual variables (backward).
// Q is the coarse space: a primal step, with every dual point moved by its prediction from the
// primal ones (LeastSquaresProblem::dual_prediction: barycentric on its face, midpoint of its
// edge). S is the exact energy of M on that space, Hermitian positive definite, a matrix over the
// primal variables only with the pattern of the vertices of pairs of neighbouring faces: its
// factorisation is LSCM-sized where the whole system's has about 3x the unknowns (method.md §4:
// the dual points eliminated for H alone leave the cotan-sized telescoped system, but their
// exact Schur complement is dense, so the primal space with predicted dual points stands in for
// it). The dual sweeps treat what the prediction misses (high-frequency dual displacements).
// Symmetric (forward then backward sweeps around an exact coarse solve): a valid CG
// preconditioner.
class TwoLevelPreconditioner {
 public:
  using CSpMat = Eigen::SparseMatrix<std::complex<double>>;
  using RSpMat = Eigen::SparseMatrix<double>;

  struct Options {
    // Gauss-Seidel sweeps over the dual variables before and after the coarse solve.
    int sweeps = 1;
    // S rerouted onto the kept pattern (sparsify()); false: S as it is, with the fill of the
    // pairs of faces (face.obj: 1.94e8 flops against 4.17e7, CG steps 2-20 against 3-13).
    bool sparsify = true;
  };

  // q: the m x nc coarse space (real weights), dual[k]: whether variable k is a dual point's;
  // keep: the coarse pairs (i < j) S keeps (the mesh's edges), sorted.
  TwoLevelPreconditioner(RSpMat q, std::vector<char> dual, std::vector<std::pair<int, int>> keep,
                         Options options)
      : coarse_n_(static_cast<int>(q.cols())),
        dual_(std::move(dual)),
        keep_(std::move(keep)),
        options_(options) {
    configure_cholmod(&llt_.cholmod());
    llt_.cholmod().supernodal = CHOLMOD_SUPERNODAL;
    for (int k = 0; k < static_cast<int>(dual_.size()); ++k)
      if (dual_[k]) dual_list_.push_back(k);
    // Real Q and Q^T (complex copies held 0.24 GB at 1M faces; the products below are loops).
    qt_ = q.transpose();
    q_ = std::move(q);
    adjacency_.resize(coarse_n_);
    for (const auto& [i, j] : keep_) {
      adjacency_[i].push_back(j);
      adjacency_[j].push_back(i);
    }
    for (auto& a : adjacency_) std::sort(a.begin(), a.end());
  }

  int coarse_size() const { return coarse_n_; }

  // M given by its upper triangle. False when S is not positive definite. The first call (and
  // one whose `upper` differs in size or entry count) builds the plan on upper's pattern; the
  // later ones only compute values on it (upper's pattern must then be the same).
  bool factorize(const CSpMat& upper);

  Eigen::VectorXcd solve(const Eigen::VectorXcd& b) const {
    Eigen::VectorXcd x = Eigen::VectorXcd::Zero(b.size());
    for (int s = 0; s < options_.sweeps; ++s) sweep(b, &x, true);
    // b - M x, x nonzero only on the dual variables yet: M's dual columns alone, each the
    // upper triangle's column (rows i <= k, M(i, k)) and then its row (columns c > k, M(c, k) =
    // conj(M(k, c))).
    Eigen::VectorXcd r = b;
    {
      const int* outer = upper_->outerIndexPtr();
      const int* inner = upper_->innerIndexPtr();
      const std::complex<double>* val = upper_->valuePtr();
      for (int k : dual_list_) {
        const double xr = x[k].real(), xi = x[k].imag();
        for (int idx = outer[k]; idx < col_end_[k]; ++idx) {
          const double vr = val[idx].real(), vi = val[idx].imag();
          r[inner[idx]] -= std::complex<double>(vr * xr - vi * xi, vr * xi + vi * xr);
        }
        for (int e = row_begin_[k]; e < row_begin_[k + 1]; ++e) {
          const double vr = row_val_[e].real(), vi = row_val_[e].imag();
          r[row_col_[e]] -= std::complex<double>(vr * xr + vi * xi, vr * xi - vi * xr);
        }
      }
    }
    // Q^T r, by Q's columns (each sum in increasing rows, as the product by Q^T).
    Eigen::VectorXcd rc(coarse_n_);
    for (int j = 0; j < coarse_n_; ++j) {
      std::complex<double> sum = 0;
      for (RSpMat::InnerIterator it(q_, j); it; ++it) sum += it.value() * r[it.row()];
      rc[j] = sum;
    }
    const Eigen::VectorXcd xc = s_.rows() < kSimplicialMaxUnknowns
                                    ? Eigen::VectorXcd(simplicial_.solve(rc))
                                    : Eigen::VectorXcd(llt_.solve(rc));
    {
      Eigen::VectorXcd qx = Eigen::VectorXcd::Zero(x.size());
      for (int j = 0; j < coarse_n_; ++j)
        for (RSpMat::InnerIterator it(q_, j); it; ++it) qx[it.row()] += it.value() * xc[j];
      x += qx;
    }
    for (int s = 0; s < options_.sweeps; ++s) sweep(b, &x, false);
    if (trace_enabled() && !x.allFinite())
      std::fprintf(stderr, "[unfold] two-level: non-finite solve\n");
    return x;
  }

  // For tests: M (both triangles, from the upper triangle and its rows as the sweeps read
  // them) and S (upper triangle) of the last factorize(), the coarse space Q, the kept pairs
  // and the dual flags given to the constructor.
  CSpMat full_matrix() const;
  const CSpMat& coarse_matrix() const { return s_; }
  const RSpMat& coarse_space() const { return q_; }
  const std::vector<std::pair<int, int>>& kept_pairs() const { return keep_; }
  const std::vector<char>& dual() const { return dual_; }

 private:
  // The fixed patterns of S and its off-pattern entries, and the rows of upper's pattern.
  void build_plan(const CSpMat& upper);
  // S = Q^T M Q on the patterns of s_ (and off_ when sparsifying), then sparsify().
  void fill_coarse(const CSpMat& upper);
  // S rerouted onto the kept pattern (two_level_preconditioner.cc says how).
  void sparsify();

  // One Gauss-Seidel sweep over the dual variables on M x = b (M Hermitian): row k of M is
  // conj(M(i, k)) over the upper triangle's column k (i <= k), then M(k, c) over its row k
  // (c > k).
  void sweep(const Eigen::VectorXcd& b, Eigen::VectorXcd* x_out, bool forward) const {
    Eigen::VectorXcd& x = *x_out;
    const int* outer = upper_->outerIndexPtr();
    const int* inner = upper_->innerIndexPtr();
    const std::complex<double>* val = upper_->valuePtr();
    const int n = static_cast<int>(dual_list_.size());
    for (int t = 0; t < n; ++t) {
      const int k = dual_list_[forward ? t : n - 1 - t];
      // The products in real arithmetic (std::complex's product checks every result for NaN).
      double mr = 0, mi = 0;
      for (int idx = outer[k]; idx < col_end_[k]; ++idx) {
        const double vr = val[idx].real(), vi = val[idx].imag();
        const double xr = x[inner[idx]].real(), xi = x[inner[idx]].imag();
        mr += vr * xr + vi * xi;
        mi += vr * xi - vi * xr;
      }
      for (int e = row_begin_[k]; e < row_begin_[k + 1]; ++e) {
        const double vr = row_val_[e].real(), vi = row_val_[e].imag();
        const double xr = x[row_col_[e]].real(), xi = x[row_col_[e]].imag();
        mr += vr * xr - vi * xi;
        mi += vr * xi + vi * xr;
      }
      x[k] += (b[k] - std::complex<double>(mr, mi)) * diag_inv_[k];
    }
  }

  int coarse_n_ = 0;                         // Q's columns
  RSpMat q_, qt_;                            // Q and Q^T
  std::vector<std::vector<int>> adjacency_;  // of keep_, per coarse variable, sorted
  std::vector<char> dual_;
  std::vector<int> dual_list_;
  std::vector<std::pair<int, int>> keep_;
  Options options_;
  // M: the upper triangle given to the last factorize() (ComplexPreconditioner's matrix, which
  // keeps its values until the next one), its columns read in place; its rows (the lower
  // triangle) copied in row order: row_col_/row_val_[row_begin_[r]..row_begin_[r+1]) the columns
  // c > r of row r and M(r, c), from row_pos_ (their positions in upper's value array);
  // col_end_[c], the end of column c's rows <= c. A full copy of both triangles held 0.56 GB at
  // 1M faces (the run's largest allocation); reading the rows through row_pos_ instead of a copy
  // made every CG step 20% slower there (cache misses: 332 -> 416 ms a step).
  const CSpMat* upper_ = nullptr;
  std::vector<int> row_begin_, row_col_, row_pos_, col_end_;
  std::vector<std::complex<double>> row_val_;
  CSpMat s_;  // S (upper)
  // The plan (build_plan): the upper input's size and entry count it was built for; off_: the
  // entries of Q^T M Q (upper) off s_'s pattern (sparsify: the opposite vertices of an edge's
  // faces), each rerouted through the common neighbours of its two ends,
  // common_[common_begin_[e]..common_begin_[e+1]) for the e-th entry of off_ (column-major).
  // Positions in s_ are found by binary search in its short sorted columns, not stored.
  Eigen::Index plan_rows_ = -1, plan_nnz_ = -1;
  CSpMat off_;
  std::vector<int> common_begin_, common_;
  std::vector<double> diag_inv_;
  // Below this many coarse unknowns Eigen's simplicial LL^H (no supernodal set-up; as the
  // telescoped system's kSimplicialMaxUnknowns), above CHOLMOD's supernodal one.
  static constexpr int kSimplicialMaxUnknowns = 8000;
  Eigen::SimplicialLLT<CSpMat, Eigen::Upper> simplicial_;
  Eigen::CholmodSupernodalLLT<CSpMat, Eigen::Upper> llt_;
  bool analyzed_ = false;
  Eigen::Index analyzed_nnz_ = 0;
};

}  // namespace unfold::internal
