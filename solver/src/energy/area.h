// The area term A of method.md §5 (Remark 4): per triangle of the quad mesh, its doubled UV
// area minus its doubled 3D area, Im(conj(z1 - z0)(z2 - z0)) - target; quadratic in z, so its
// second derivatives are constant.
#pragma once

#include <vector>

#include "energy/problem.h"

namespace unfold::internal {

struct AreaBlocks {
  static constexpr bool kHasSecondDerivatives = true;

  static int eval(const Block& b, const std::vector<cplx>& z, double r[2], double g[2][8]) {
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
  static double energy(const Block& b, const std::vector<cplx>& z) {
    const double r = cross(z[b.var[1]] - z[b.var[0]], z[b.var[2]] - z[b.var[0]]) - b.target;
    return r * r;
  }
  // r = cross(z1 - z0, z2 - z0) - t: 1/2 dz^T nabla^2 r dz = sum over the cyclic pairs
  // (k, l) of cross(dz_k, dz_l) = dx_k dy_l - dy_k dx_l.
  template <typename F>
  static void second_derivatives(const F& f) {
    for (int k = 0; k < 3; ++k) {
      const int l = (k + 1) % 3;
      f(2 * k, 2 * l + 1, 1.0);
      f(2 * l + 1, 2 * k, 1.0);
      f(2 * k + 1, 2 * l, -1.0);
      f(2 * l, 2 * k + 1, -1.0);
    }
  }
  // cross(a, b) = Im(conj(a) b) = conj(a) (-i/2) b + conj(b) (i/2) a.
  template <typename F>
  static void hermitian_second_derivatives(const F& f) {
    using C = std::complex<double>;
    for (int k = 0; k < 3; ++k) {
      const int l = (k + 1) % 3;
      f(k, l, C(0, -0.5));
      f(l, k, C(0, 0.5));
    }
  }
};

// A, normalised by the squared mean face area.
inline void add_area_term(const ConformalStructure& cs, double weight, LeastSquaresProblem* p) {
  const double a = cs.mean_face_area;
  p->scale[kTermArea] = weight / (a * a);
  if (weight > 0)
    for (const auto& t : cs.area_triangles) {
      Block b;
      b.type = BlockType::kArea;
      b.term = kTermArea;
      b.nz = 3;
      b.var = {t.i, t.j, t.k, 0};
      b.target = t.doubled_area;
      p->blocks.push_back(b);
    }
}

}  // namespace unfold::internal
