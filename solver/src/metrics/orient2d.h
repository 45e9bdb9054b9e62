// The exact sign of a 2D orientation (Shewchuk 1997, "Adaptive precision floating-point
// arithmetic and fast robust geometric predicates"): the double determinant when its error
// bound proves the sign, else the determinant expanded exactly into a floating-point expansion.
// Used where a count must agree with the coordinates as stored (layout_defects.cc): a sliver whose
// UV area rounds to zero or to the wrong sign in plain doubles is decided by what the file holds.
#pragma once

#include <cmath>

#include "unfold/mesh.h"

namespace unfold::internal {

namespace orient2d_detail {

inline void two_sum(double a, double b, double* s, double* e) {
  *s = a + b;
  const double bv = *s - a, av = *s - bv;
  *e = (a - av) + (b - bv);
}

// Adds b to the nonoverlapping expansion e[0..n) (increasing magnitude); returns the new size.
inline int grow(double* e, int n, double b) {
  double q = b;
  for (int i = 0; i < n; ++i) two_sum(q, e[i], &q, &e[i]);
  e[n] = q;
  return n + 1;
}

}  // namespace orient2d_detail

// +1 when a, b, c run counter-clockwise, -1 clockwise, 0 when collinear (exactly).
inline int orient2d_sign(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  const double l = (a[0] - c[0]) * (b[1] - c[1]);
  const double r = (a[1] - c[1]) * (b[0] - c[0]);
  const double det = l - r;
  // Shewchuk's ccwerrboundA: (3 + 16 eps) eps.
  const double bound = 3.3306690738754716e-16 * (std::fabs(l) + std::fabs(r));
  if (det > bound) return 1;
  if (-det > bound) return -1;
  if (!std::isfinite(det)) return 0;
  // det = sum of the six products a0 b1 - a0 c1 - a1 b0 + a1 c0 + b0 c1 - b1 c0, each split
  // exactly by fma into product + error and summed exactly.
  using orient2d_detail::grow;
  const double x[6] = {a[0], -a[0], -a[1], a[1], b[0], -b[1]};
  const double y[6] = {b[1], c[1], b[0], c[0], c[1], c[0]};
  double e[12];
  int n = 0;
  for (int i = 0; i < 6; ++i) {
    const double p = x[i] * y[i];
    n = grow(e, n, std::fma(x[i], y[i], -p));
    n = grow(e, n, p);
  }
  for (int i = n - 1; i >= 0; --i)
    if (e[i] != 0) return e[i] > 0 ? 1 : -1;
  return 0;
}

}  // namespace unfold::internal
