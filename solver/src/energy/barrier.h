// The area barrier of the injectivity safeguard (not a paper term; disc/fold_safeguard.h):
// target / Im(conj(z1 - z0)(z2 - z0)) - 1 per flip triangle, infinite at a flip. Not a
// polynomial: Gauss-Newton only.
#pragma once

#include <limits>
#include <vector>

#include "energy/problem.h"

namespace unfold::internal {

struct BarrierBlocks {
  static constexpr bool kHasSecondDerivatives = false;

  static int eval(const Block& b, const std::vector<cplx>& z, double r[2], double g[2][8]) {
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
  static double energy(const Block& b, const std::vector<cplx>& z) {
    const double c = cross(z[b.var[1]] - z[b.var[0]], z[b.var[2]] - z[b.var[0]]);
    if (!(c > 0)) return std::numeric_limits<double>::infinity();
    const double r = b.target / c - 1.0;
    return r * r;
  }
  template <typename F>
  static void second_derivatives(const F&) {}
  template <typename F>
  static void hermitian_second_derivatives(const F&) {}
};

// The barrier on every flip triangle, target = its 3D area times `area_scale` (the UV/3D area
// ratio of the layout). Its weight, scale[kTermBarrier], is set by the safeguard per stage.
void add_barrier_blocks(const ConformalStructure& cs, double area_scale, LeastSquaresProblem* p);

}  // namespace unfold::internal
