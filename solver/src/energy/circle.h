// The circle term C of method.md §5: |z|^2 - 1 per boundary vertex that is not fixed (the
// discrete Riemann map's boundary on the unit circle).
#pragma once

#include <functional>
#include <vector>

#include "energy/problem.h"

namespace unfold::internal {

struct CircleBlocks {
  static constexpr bool kHasSecondDerivatives = true;

  static int eval(const Block& b, const std::vector<cplx>& z, double r[2], double g[2][8]) {
    const cplx p = z[b.var[0]];
    r[0] = std::norm(p) - 1.0;
    g[0][0] = 2 * p.real();
    g[0][1] = 2 * p.imag();
    return 1;
  }
  static double energy(const Block& b, const std::vector<cplx>& z) {
    const double r = std::norm(z[b.var[0]]) - 1.0;
    return r * r;
  }
  template <typename F>
  static void second_derivatives(const F& f) {  // |z0|^2 - 1
    f(0, 0, 2.0);
    f(1, 1, 2.0);
  }
  template <typename F>
  static void hermitian_second_derivatives(const F& f) {
    f(0, 0, std::complex<double>(1, 0));
  }
};

// C, not normalised; it sums over the boundary vertices that are not fixed.
inline void add_circle_term(const ConformalStructure& cs, double weight, const std::function<bool(int)>& is_fixed,
                            LeastSquaresProblem* p) {
  p->scale[kTermCircle] = weight;
  if (weight > 0)
    for (int v : cs.circle_vertices) {
      if (is_fixed(v)) continue;
      Block b;
      b.type = BlockType::kCircle;
      b.term = kTermCircle;
      b.nz = 1;
      b.var[0] = v;
      p->blocks.push_back(b);
    }
}

}  // namespace unfold::internal
