// The two-level preconditioner of the Gauss-Newton solves on the dual structure: an LSCM-sized
// factorisation instead of one of the whole system (vertices, face and boundary dual points).
#pragma once

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <complex>
#include <cstdio>
#include <iterator>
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
    // Only the complex Q and Q^T are kept (the real ones held 84 MB more at 1M faces).
    {
      const RSpMat qt = q.transpose();
      qc_ = q.cast<std::complex<double>>();
      qtc_ = qt.cast<std::complex<double>>();
    }
    q = RSpMat();
    adjacency_.resize(coarse_n_);
    for (const auto& [i, j] : keep_) {
      adjacency_[i].push_back(j);
      adjacency_[j].push_back(i);
    }
    for (auto& a : adjacency_) std::sort(a.begin(), a.end());
  }

  int coarse_size() const { return coarse_n_; }

  // M given by its upper triangle. False when S is not positive definite.
  bool factorize(const CSpMat& upper) {
    {
      TraceTimer t("two-level coarse matrix");
      m_ = upper.selfadjointView<Eigen::Upper>();
      const CSpMat mq = m_ * qc_;
      const CSpMat s = qtc_ * mq;
      s_ = s.triangularView<Eigen::Upper>();
      s_.makeCompressed();
      if (options_.sparsify) sparsify();
    }
    diag_inv_.assign(m_.rows(), 0.0);
    for (int k : dual_list_) {
      const double d = m_.coeff(k, k).real();
      diag_inv_[k] = d > 0 ? 1.0 / d : 0.0;
    }
    const bool simplicial = s_.rows() < kSimplicialMaxUnknowns;
    if (!analyzed_ || s_.nonZeros() != analyzed_nnz_) {
      TraceTimer t("two-level analyze");
      if (simplicial) {
        simplicial_.analyzePattern(s_);
      } else {
        llt_.analyzePattern(s_);
        if (trace_enabled())
          std::fprintf(stderr, "[unfold] two-level coarse n %d nnz %ld nnz(L) %.0f flops %.3g\n",
                       int(s_.rows()), long(s_.nonZeros()), llt_.cholmod().lnz, llt_.cholmod().fl);
      }
      analyzed_ = true;
      analyzed_nnz_ = s_.nonZeros();
    }
    TraceTimer t("two-level factorize");
    bool ok;
    if (simplicial) {
      simplicial_.factorize(s_);
      ok = simplicial_.info() == Eigen::Success;
    } else {
      llt_.factorize(s_);
      ok = llt_.info() == Eigen::Success;
    }
    if (trace_enabled() && !ok)
      std::fprintf(stderr, "[unfold] two-level: coarse factorisation failed\n");
    return ok;
  }

  Eigen::VectorXcd solve(const Eigen::VectorXcd& b) const {
    Eigen::VectorXcd x = Eigen::VectorXcd::Zero(b.size());
    for (int s = 0; s < options_.sweeps; ++s) sweep(b, &x, true);
    // b - M x, x nonzero only on the dual variables yet: M's dual columns alone.
    Eigen::VectorXcd r = b;
    {
      const int* outer = m_.outerIndexPtr();
      const int* inner = m_.innerIndexPtr();
      const std::complex<double>* val = m_.valuePtr();
      for (int k : dual_list_) {
        const double xr = x[k].real(), xi = x[k].imag();
        for (int idx = outer[k]; idx < outer[k + 1]; ++idx) {
          const double vr = val[idx].real(), vi = val[idx].imag();
          r[inner[idx]] -= std::complex<double>(vr * xr - vi * xi, vr * xi + vi * xr);
        }
      }
    }
    const Eigen::VectorXcd rc = qtc_ * r;
    const Eigen::VectorXcd xc = s_.rows() < kSimplicialMaxUnknowns
                                    ? Eigen::VectorXcd(simplicial_.solve(rc))
                                    : Eigen::VectorXcd(llt_.solve(rc));
    x += qc_ * xc;
    for (int s = 0; s < options_.sweeps; ++s) sweep(b, &x, false);
    if (trace_enabled() && !x.allFinite())
      std::fprintf(stderr, "[unfold] two-level: non-finite solve\n");
    return x;
  }

 private:
  // S on the kept pattern (the mesh's edges, from the dual points' prediction), by rerouting:
  // an entry -w (w > 0) between the two opposite vertices k, l of an edge's faces (the only
  // entries off that pattern: H's residual of the edge, whose dual difference holds z_k - z_l)
  // is w |x_k - x_l|^2 less the diagonal w |x_k|^2 + w |x_l|^2; that edge term is replaced by
  // the paths through the common neighbours c (n of them), sum_c (2 w / n) (|x_k - x_c|^2 +
  // |x_c - x_l|^2) >= w |x_k - x_l|^2. The result is at least S (positive definite), keeps S's
  // translations (its null space without damping) and has the cotan pattern. What is left of an
  // entry (an imaginary part, a positive real part, no common neighbour) goes onto both
  // diagonals by its modulus (also positive semi-definite).
  void sparsify() {
    const int n = static_cast<int>(s_.rows());
    const std::vector<std::vector<int>>& adj = adjacency_;
    std::vector<Eigen::Triplet<std::complex<double>>> t;
    std::vector<double> extra(n, 0.0);
    std::vector<int> common;
    for (int j = 0; j < s_.outerSize(); ++j)
      for (CSpMat::InnerIterator it(s_, j); it; ++it) {
        const int i = static_cast<int>(it.row());
        if (i == j || std::binary_search(keep_.begin(), keep_.end(), std::make_pair(i, j))) {
          t.emplace_back(i, j, it.value());
          continue;
        }
        std::complex<double> rest = it.value();
        const double w = -rest.real();
        common.clear();
        std::set_intersection(adj[i].begin(), adj[i].end(), adj[j].begin(), adj[j].end(),
                              std::back_inserter(common));
        if (w > 0 && !common.empty()) {
          rest = std::complex<double>(0, rest.imag());
          extra[i] -= w;
          extra[j] -= w;
          const double wc = 2 * w / static_cast<double>(common.size());
          for (int c : common) {
            extra[i] += wc;
            extra[j] += wc;
            extra[c] += 2 * wc;
            t.emplace_back(std::min(i, c), std::max(i, c), -wc);
            t.emplace_back(std::min(j, c), std::max(j, c), -wc);
          }
        }
        extra[i] += std::abs(rest);
        extra[j] += std::abs(rest);
      }
    for (int k = 0; k < n; ++k) t.emplace_back(k, k, extra[k]);
    CSpMat sp(n, n);
    sp.setFromTriplets(t.begin(), t.end());
    s_ = sp;
    s_.makeCompressed();
  }

  // One Gauss-Seidel sweep over the dual variables on M x = b (M Hermitian: row k of M is the
  // conjugate of column k).
  void sweep(const Eigen::VectorXcd& b, Eigen::VectorXcd* x_out, bool forward) const {
    Eigen::VectorXcd& x = *x_out;
    const int* outer = m_.outerIndexPtr();
    const int* inner = m_.innerIndexPtr();
    const std::complex<double>* val = m_.valuePtr();
    const int n = static_cast<int>(dual_list_.size());
    for (int t = 0; t < n; ++t) {
      const int k = dual_list_[forward ? t : n - 1 - t];
      // conj(M_ik) x_i in real arithmetic (std::complex's product checks every result for NaN).
      double mr = 0, mi = 0;
      for (int idx = outer[k]; idx < outer[k + 1]; ++idx) {
        const double vr = val[idx].real(), vi = val[idx].imag();
        const double xr = x[inner[idx]].real(), xi = x[inner[idx]].imag();
        mr += vr * xr + vi * xi;
        mi += vr * xi - vi * xr;
      }
      x[k] += (b[k] - std::complex<double>(mr, mi)) * diag_inv_[k];
    }
  }

  int coarse_n_ = 0;                         // Q's columns
  CSpMat qc_, qtc_;                          // Q and Q^T, complex
  std::vector<std::vector<int>> adjacency_;  // of keep_, per coarse variable, sorted
  std::vector<char> dual_;
  std::vector<int> dual_list_;
  std::vector<std::pair<int, int>> keep_;
  Options options_;
  CSpMat m_, s_;  // M (both triangles), S (upper)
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
