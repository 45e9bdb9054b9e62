// The flip barrier, see flip_barrier.h.
#include "minimize/flip_barrier.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace unfold::internal {

void step_to_dz(const LeastSquaresProblem& p, const Eigen::VectorXd& dx, std::vector<cplx>* dz) {
  dz->assign(p.num_unknowns, 0.0);
  for (int u = 0; u < p.num_unknowns; ++u) {
    double c[2];
    for (int d = 0; d < 2; ++d) {
      const CoordMap& m = p.coords[2 * u + d];
      c[d] = 0;
      for (int t = 0; t < m.n; ++t) c[d] += m.w[t] * dx[m.dof[t]];
    }
    (*dz)[u] = cplx(c[0], c[1]);
  }
}

double flip_free_step(const LeastSquaresProblem& p, const std::vector<cplx>& z, const std::vector<cplx>& dz) {
  double alpha = 1.0;
  for (const auto& t : p.flip_triangles) {
    const cplx a = z[t[1]] - z[t[0]], b = z[t[2]] - z[t[0]];
    const cplx da = dz[t[1]] - dz[t[0]], db = dz[t[2]] - dz[t[0]];
    const double c0 = cross(a, b), c1 = cross(a, db) + cross(da, b), c2 = cross(da, db);
    double root = std::numeric_limits<double>::infinity();
    if (std::abs(c2) < 1e-300 * (std::abs(c0) + std::abs(c1))) {
      if (c1 < 0) root = -c0 / c1;
    } else {
      const double disc = c1 * c1 - 4 * c0 * c2;
      if (disc >= 0) {
        const double sq = std::sqrt(disc);
        // Numerically stable roots.
        const double q = -0.5 * (c1 + (c1 >= 0 ? sq : -sq));
        const double r1 = q / c2, r2 = q != 0 ? c0 / q : std::numeric_limits<double>::infinity();
        for (double rr : {r1, r2})
          if (rr > 0) root = std::min(root, rr);
      }
    }
    if (root < 1.25) alpha = std::min(alpha, 0.8 * root);
  }
  return alpha;
}

bool polyline_self_intersects(const std::vector<cplx>& z, const std::vector<int>& loop) {
  // Uniform grid over the segments' bounding boxes; exact orientation tests per candidate pair.
  const int n = static_cast<int>(loop.size());
  if (n < 4) return false;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int v : loop) {
    x0 = std::min(x0, z[v].real()); x1 = std::max(x1, z[v].real());
    y0 = std::min(y0, z[v].imag()); y1 = std::max(y1, z[v].imag());
  }
  const int g = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(n))));
  const double sx = (x1 - x0) / g + 1e-300, sy = (y1 - y0) / g + 1e-300;
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(g) * g);
  auto cell = [&](double v, double lo, double s) { return std::clamp(static_cast<int>((v - lo) / s), 0, g - 1); };
  for (int k = 0; k < n; ++k) {
    const cplx a = z[loop[k]], b = z[loop[(k + 1) % n]];
    const int cx0 = cell(std::min(a.real(), b.real()), x0, sx), cx1 = cell(std::max(a.real(), b.real()), x0, sx);
    const int cy0 = cell(std::min(a.imag(), b.imag()), y0, sy), cy1 = cell(std::max(a.imag(), b.imag()), y0, sy);
    for (int cx = cx0; cx <= cx1; ++cx)
      for (int cy = cy0; cy <= cy1; ++cy) cells[static_cast<std::size_t>(cx) * g + cy].push_back(k);
  }
  auto orient = [](cplx a, cplx b, cplx c) { return cross(b - a, c - a); };
  for (const auto& c : cells)
    for (std::size_t s = 0; s < c.size(); ++s)
      for (std::size_t t = s + 1; t < c.size(); ++t) {
        const int i = c[s], j = c[t];
        if (std::abs(i - j) <= 1 || std::abs(i - j) == n - 1) continue;  // neighbours share a vertex
        const cplx a = z[loop[i]], b = z[loop[(i + 1) % n]], p = z[loop[j]], q = z[loop[(j + 1) % n]];
        const double d1 = orient(a, b, p), d2 = orient(a, b, q), d3 = orient(p, q, a), d4 = orient(p, q, b);
        if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0) return true;
      }
  return false;
}

int count_flips(const LeastSquaresProblem& p, const std::vector<cplx>& z) {
  int n = 0;
  for (const auto& t : p.flip_triangles) n += cross(z[t[1]] - z[t[0]], z[t[2]] - z[t[0]]) <= 0;
  return n;
}

}  // namespace unfold::internal
