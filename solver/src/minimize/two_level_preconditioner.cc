// The two-level preconditioner (two_level_preconditioner.h). Its coarse matrix S = Q^T M Q is
// computed numerically on patterns fixed at the first factorisation: the Eigen sparse*sparse
// products it replaces redid their symbolic work and allocations on every call and took as long
// as the numeric factorisation itself (docs/benchmarks.md, issue 21).
#include "minimize/two_level_preconditioner.h"

#include <cstdint>
#include <cstdio>
#include <iterator>

#include "trace.h"

namespace unfold::internal {
namespace {

using cplx = std::complex<double>;
using CSpMat = TwoLevelPreconditioner::CSpMat;

// The position of entry (row, col) in a compressed column-major matrix, -1 when not stored.
inline std::int64_t find_entry(const CSpMat& a, int row, int col) {
  const int* inner = a.innerIndexPtr();
  const int* begin = inner + a.outerIndexPtr()[col];
  const int* end = inner + a.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  return it != end && *it == row ? it - inner : -1;
}

// A compressed column-major pattern with zero values, written in place (a Map's copy would hold
// it twice: M's has 5.4M entries, about 108 MB, at 400k faces).
void set_pattern(int rows, const std::vector<int>& outer, const std::vector<int>& inner, CSpMat* a) {
  const int cols = static_cast<int>(outer.size()) - 1;
  *a = CSpMat(rows, cols);
  a->resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), a->outerIndexPtr());
  std::copy(inner.begin(), inner.end(), a->innerIndexPtr());
  std::fill(a->valuePtr(), a->valuePtr() + inner.size(), cplx(0));
}

}  // namespace

void TwoLevelPreconditioner::build_plan(const CSpMat& upper) {
  TraceTimer t("two-level plan");
  const int m = static_cast<int>(upper.rows());
  // upper's rows: row r's entries M(r, c), c > r, in increasing c (the order a full copy's
  // column r held them, so the sweeps sum in the same order), and where each column's rows
  // <= c end (upper holds no others, but they would be skipped).
  {
    const int* outer = upper.outerIndexPtr();
    const int* inner = upper.innerIndexPtr();
    col_end_.assign(m, 0);
    row_begin_.assign(m + 1, 0);
    for (int c = 0; c < m; ++c) {
      int idx = outer[c];
      for (; idx < outer[c + 1] && inner[idx] <= c; ++idx)
        if (inner[idx] < c) ++row_begin_[inner[idx] + 1];
      col_end_[c] = idx;
    }
    for (int r = 0; r < m; ++r) row_begin_[r + 1] += row_begin_[r];
    row_col_.assign(row_begin_[m], 0);
    row_pos_.assign(row_begin_[m], 0);
    std::vector<int> next(row_begin_.begin(), row_begin_.end() - 1);
    for (int c = 0; c < m; ++c)
      for (int idx = outer[c]; idx < col_end_[c]; ++idx)
        if (inner[idx] < c) {
          row_col_[next[inner[idx]]] = c;
          row_pos_[next[inner[idx]]++] = idx;
        }
  }
  // Q^T M Q's pattern (upper), symbolically, column by column: column j holds the coarse
  // variables of the rows of Q of M's entries in the columns of Q's column j's rows. With
  // sparsify it is split into s_ (the diagonal and the kept pairs, all in it: a kept pair
  // predicts a dual point k, so M(k, k) couples them) and off_ (the rest, rerouted by
  // sparsify() through the common neighbours of its ends, listed here). The patterns are built
  // in flat arrays: with per-column vectors and Map copies the plan took 0.41-0.67 s and the
  // 400k disc's max RSS rose 1.49 -> 1.57 GB; flat, 0.16 s and 1.49 GB.
  const int n = coarse_n_;
  if (options_.sparsify) {
    std::vector<int> outer(n + 1, 0);
    for (int j = 0; j < n; ++j) outer[j + 1] = 1;
    for (const auto& [i, j] : keep_) ++outer[j + 1];
    for (int j = 0; j < n; ++j) outer[j + 1] += outer[j];
    std::vector<int> inner(outer[n]), next(outer.begin(), outer.end() - 1);
    for (const auto& [i, j] : keep_) inner[next[j]++] = i;  // keep_ sorted: rows increase
    for (int j = 0; j < n; ++j) inner[outer[j + 1] - 1] = j;  // the diagonal last
    set_pattern(n, outer, inner, &s_);
  }
  std::vector<int> outer(n + 1, 0), inner, rows, mark(n, -1);
  for (int j = 0; j < n; ++j) {
    rows.clear();
    // The rows k of M's column l (upper's column, then its row l).
    auto each_row = [&](int l, auto&& f) {
      for (int idx = upper.outerIndexPtr()[l]; idx < col_end_[l]; ++idx) f(upper.innerIndexPtr()[idx]);
      for (int e = row_begin_[l]; e < row_begin_[l + 1]; ++e) f(row_col_[e]);
    };
    for (RSpMat::InnerIterator qj(q_, j); qj; ++qj)
      each_row(static_cast<int>(qj.row()), [&](int k) {
        for (RSpMat::InnerIterator qi(qt_, k); qi; ++qi) {
          const int i = static_cast<int>(qi.row());
          if (i <= j && mark[i] != j) {
            mark[i] = j;
            if (!options_.sparsify || find_entry(s_, i, j) < 0) rows.push_back(i);
          }
        }
      });
    std::sort(rows.begin(), rows.end());
    inner.insert(inner.end(), rows.begin(), rows.end());
    outer[j + 1] = static_cast<int>(inner.size());
  }
  common_begin_.clear();
  common_.clear();
  if (!options_.sparsify) {
    set_pattern(n, outer, inner, &s_);
    off_ = CSpMat();
  } else {
    set_pattern(n, outer, inner, &off_);
    common_begin_.reserve(off_.nonZeros() + 1);
    common_begin_.push_back(0);
    for (int j = 0; j < n; ++j)
      for (CSpMat::InnerIterator it(off_, j); it; ++it) {
        const int i = static_cast<int>(it.row());
        std::set_intersection(adjacency_[i].begin(), adjacency_[i].end(), adjacency_[j].begin(),
                              adjacency_[j].end(), std::back_inserter(common_));
        common_begin_.push_back(static_cast<int>(common_.size()));
      }
    common_.shrink_to_fit();
  }
  plan_rows_ = upper.rows();
  plan_nnz_ = upper.nonZeros();
  analyzed_ = false;
  if (trace_enabled())
    std::fprintf(stderr, "[unfold] two-level plan: M nnz %ld, S nnz %ld, off-pattern %ld (%zu common)\n",
                 long(upper.nonZeros()), long(s_.nonZeros()), long(off_.nonZeros()), common_.size());
}

TwoLevelPreconditioner::CSpMat TwoLevelPreconditioner::full_matrix() const {
  if (upper_ == nullptr) return CSpMat();
  const int m = static_cast<int>(upper_->rows());
  std::vector<Eigen::Triplet<cplx>> t;
  for (int k = 0; k < m; ++k) {
    for (int idx = upper_->outerIndexPtr()[k]; idx < col_end_[k]; ++idx)
      t.emplace_back(upper_->innerIndexPtr()[idx], k, upper_->valuePtr()[idx]);
    for (int e = row_begin_[k]; e < row_begin_[k + 1]; ++e)
      t.emplace_back(row_col_[e], k, std::conj(row_val_[e]));
  }
  CSpMat full(m, m);
  full.setFromTriplets(t.begin(), t.end());
  return full;
}

void TwoLevelPreconditioner::fill_coarse(const CSpMat& upper) {
  std::fill(s_.valuePtr(), s_.valuePtr() + s_.nonZeros(), cplx(0));
  if (off_.nonZeros() > 0) std::fill(off_.valuePtr(), off_.valuePtr() + off_.nonZeros(), cplx(0));
  // S(a, b) for a <= b, into s_ or off_ (every pair is in one of them: their union is Q^T M Q's
  // pattern).
  auto add = [&](int a, int b, cplx v) {
    std::int64_t pos = find_entry(s_, a, b);
    if (pos >= 0) {
      s_.valuePtr()[pos] += v;
      return;
    }
    pos = find_entry(off_, a, b);
    off_.valuePtr()[pos] += v;
  };
  // S = sum over M's entries (r, c) of M(r, c) Q(r, :)^T Q(c, :), from the upper triangle:
  // an entry v at r < c also stands for conj(v) at (c, r). Q's rows (qt_'s columns) hold at most
  // 3 entries.
  for (int c = 0; c < upper.outerSize(); ++c)
    for (CSpMat::InnerIterator it(upper, c); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (r > c) continue;
      const cplx v = it.value();
      if (r == c) {
        for (RSpMat::InnerIterator qa(qt_, r); qa; ++qa)
          for (RSpMat::InnerIterator qb(qt_, r); qb; ++qb) {
            const int a = static_cast<int>(qa.row()), b = static_cast<int>(qb.row());
            if (a <= b) add(a, b, v * (qa.value() * qb.value()));
          }
        continue;
      }
      for (RSpMat::InnerIterator qa(qt_, r); qa; ++qa)
        for (RSpMat::InnerIterator qb(qt_, c); qb; ++qb) {
          const int a = static_cast<int>(qa.row()), b = static_cast<int>(qb.row());
          const double w = qa.value() * qb.value();
          if (a < b)
            add(a, b, v * w);
          else if (a > b)
            add(b, a, std::conj(v) * w);
          else
            add(a, a, 2 * v.real() * w);
        }
    }
  if (options_.sparsify) sparsify();
}

bool TwoLevelPreconditioner::factorize(const CSpMat& upper) {
  {
    TraceTimer t("two-level coarse matrix");
    if (upper.rows() != plan_rows_ || upper.nonZeros() != plan_nnz_) build_plan(upper);
    upper_ = &upper;
    row_val_.resize(row_pos_.size());
    for (std::size_t e = 0; e < row_pos_.size(); ++e) row_val_[e] = upper.valuePtr()[row_pos_[e]];
    fill_coarse(upper);
  }
  diag_inv_.assign(upper.rows(), 0.0);
  for (int k : dual_list_) {
    const double d = upper.coeff(k, k).real();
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

// S on the kept pattern (the mesh's edges, from the dual points' prediction), by rerouting:
// an entry -w (w > 0) between the two opposite vertices k, l of an edge's faces (the only
// entries off that pattern: H's residual of the edge, whose dual difference holds z_k - z_l)
// is w |x_k - x_l|^2 less the diagonal w |x_k|^2 + w |x_l|^2; that edge term is replaced by
// the paths through the common neighbours c (n of them), sum_c (2 w / n) (|x_k - x_c|^2 +
// |x_c - x_l|^2) >= w |x_k - x_l|^2. The result is at least S (positive definite), keeps S's
// translations (its null space without damping) and has the cotan pattern. What is left of an
// entry (an imaginary part, a positive real part, no common neighbour) goes onto both
// diagonals by its modulus (also positive semi-definite). Here the off-pattern entries are
// off_'s (fill_coarse() left the kept ones in s_) and their common neighbours the plan's.
void TwoLevelPreconditioner::sparsify() {
  const int n = static_cast<int>(s_.rows());
  std::vector<double> extra(n, 0.0);
  cplx* sv = s_.valuePtr();
  int e = 0;  // off_'s entry, column-major
  for (int j = 0; j < off_.outerSize(); ++j)
    for (CSpMat::InnerIterator it(off_, j); it; ++it, ++e) {
      const int i = static_cast<int>(it.row());
      cplx rest = it.value();
      const double w = -rest.real();
      const int begin = common_begin_[e], end = common_begin_[e + 1];
      if (w > 0 && end > begin) {
        rest = cplx(0, rest.imag());
        extra[i] -= w;
        extra[j] -= w;
        const double wc = 2 * w / static_cast<double>(end - begin);
        for (int q = begin; q < end; ++q) {
          const int c = common_[q];
          extra[i] += wc;
          extra[j] += wc;
          extra[c] += 2 * wc;
          sv[find_entry(s_, std::min(i, c), std::max(i, c))] -= wc;
          sv[find_entry(s_, std::min(j, c), std::max(j, c))] -= wc;
        }
      }
      extra[i] += std::abs(rest);
      extra[j] += std::abs(rest);
    }
  // The diagonal is the last entry of each column of the upper triangle.
  for (int k = 0; k < n; ++k) sv[s_.outerIndexPtr()[k + 1] - 1] += extra[k];
}

}  // namespace unfold::internal
