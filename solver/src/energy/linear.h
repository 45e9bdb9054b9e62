// Complex-linear residuals sum_k coef_k z_k (two real rows: real and imaginary part): the
// conformal energy H of method.md §1-2 (one per quad, |(z3 - z1) - rho (z2 - z0)|^2) and the
// boundary angles B of §5. No second derivatives: Gauss-Newton is exact on them.
#pragma once

#include <array>
#include <vector>

#include "energy/problem.h"

namespace unfold::internal {

struct LinearBlocks {
  static constexpr bool kHasSecondDerivatives = false;

  // Residual rows and their gradients w.r.t. the block's real coordinates.
  // coef: the block's coefficients (LeastSquaresProblem::coefs[b.coef]).
  static int eval(const Block& b, const std::array<cplx, 4>& coef, const std::vector<cplx>& z,
                  double r[2], double g[2][8]) {
    cplx s = 0;
    for (int k = 0; k < b.nz; ++k) {
      s += coef[k] * z[b.var[k]];
      const double a = coef[k].real(), c = coef[k].imag();
      g[0][2 * k] = a;
      g[0][2 * k + 1] = -c;
      g[1][2 * k] = c;
      g[1][2 * k + 1] = a;
    }
    r[0] = s.real();
    r[1] = s.imag();
    return 2;
  }
  static double energy(const Block& b, const std::array<cplx, 4>& coef,
                       const std::vector<cplx>& z) {
    cplx s = 0;
    for (int k = 0; k < b.nz; ++k) s += coef[k] * z[b.var[k]];
    return std::norm(s);
  }
  template <typename F>
  static void second_derivatives(const F&) {}
  template <typename F>
  static void hermitian_second_derivatives(const F&) {}

  static void add(const LinearResidual& r, Term term, LeastSquaresProblem* p) {
    Block b;
    b.type = BlockType::kLinear;
    b.term = term;
    b.nz = static_cast<std::uint8_t>(r.n);
    for (int k = 0; k < r.n; ++k) b.var[k] = r.var[k];
    b.coef = static_cast<int>(p->coefs.size());
    p->coefs.push_back(r.coef);
    p->blocks.push_back(b);
  }
};

// H, normalised by the mean face area.
inline void add_conformal_term(const ConformalStructure& cs, double weight, LeastSquaresProblem* p) {
  p->scale[kTermConformal] = weight / cs.mean_face_area;
  if (weight > 0)
    for (const auto& r : cs.conformal) LinearBlocks::add(r, kTermConformal, p);
}

// B, normalised by the mean face area.
inline void add_boundary_angle_term(const ConformalStructure& cs, double weight, LeastSquaresProblem* p) {
  p->scale[kTermBoundaryAngle] = weight / cs.mean_face_area;
  if (weight > 0)
    for (const auto& r : cs.boundary_angles) LinearBlocks::add(r, kTermBoundaryAngle, p);
}

}  // namespace unfold::internal
