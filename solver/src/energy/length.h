// The length terms of method.md §5: |z0 - z1|^2 - |X0 - X1|^2 per boundary edge (L') or per
// edge (L); quadratic in z, so their second derivatives are constant.
#pragma once

#include <vector>

#include "energy/problem.h"

namespace unfold::internal {

struct LengthBlocks {
  static constexpr bool kHasSecondDerivatives = true;

  static int eval(const Block& b, const std::vector<cplx>& z, double r[2], double g[2][8]) {
    const cplx d = z[b.var[0]] - z[b.var[1]];
    r[0] = std::norm(d) - b.target;
    g[0][0] = 2 * d.real();
    g[0][1] = 2 * d.imag();
    g[0][2] = -2 * d.real();
    g[0][3] = -2 * d.imag();
    return 1;
  }
  static double energy(const Block& b, const std::vector<cplx>& z) {
    const double r = std::norm(z[b.var[0]] - z[b.var[1]]) - b.target;
    return r * r;
  }
  template <typename F>
  static void second_derivatives(const F& f) {  // |z0 - z1|^2 - t
    for (int d = 0; d < 2; ++d) {
      f(d, d, 2.0);
      f(2 + d, 2 + d, 2.0);
      f(d, 2 + d, -2.0);
      f(2 + d, d, -2.0);
    }
  }
  template <typename F>
  static void hermitian_second_derivatives(const F& f) {
    using C = std::complex<double>;
    f(0, 0, C(1, 0));
    f(1, 1, C(1, 0));
    f(0, 1, C(-1, 0));
    f(1, 0, C(-1, 0));
  }

  static void add(const std::vector<LengthEdge>& edges, Term term, LeastSquaresProblem* p) {
    for (const auto& e : edges) {
      Block b;
      b.type = BlockType::kLength;
      b.term = term;
      b.nz = 2;
      b.var = {e.i, e.j, 0, 0};
      b.target = e.length_sq;
      p->blocks.push_back(b);
    }
  }
};

// L', normalised by the fourth power of the mean boundary edge length.
inline void add_boundary_length_term(const ConformalStructure& cs, double weight, LeastSquaresProblem* p) {
  p->scale[kTermBoundaryLength] = weight / std::pow(cs.mean_boundary_edge_length, 4);
  if (weight > 0) LengthBlocks::add(cs.boundary_edges, kTermBoundaryLength, p);
}

// L, normalised by the fourth power of the mean edge length.
inline void add_edge_length_term(const ConformalStructure& cs, double weight, LeastSquaresProblem* p) {
  p->scale[kTermEdgeLength] = weight / std::pow(cs.mean_edge_length, 4);
  if (weight > 0) LengthBlocks::add(cs.all_edges, kTermEdgeLength, p);
}

}  // namespace unfold::internal
