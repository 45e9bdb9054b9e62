// Texel rasterisation and gutter dilation (raster.h).
#include "unfold/uvimage/raster.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace unfold::uvimage {
namespace {

using P = std::array<double, 2>;

// Closest point of segment ab to p: the parameter s in [0, 1] and the squared distance.
void closest_on_segment(const P& a, const P& b, const P& p, double* s, double* d2) {
  const double ex = b[0] - a[0], ey = b[1] - a[1];
  const double len2 = ex * ex + ey * ey;
  double t = len2 > 0 ? ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double dx = a[0] + t * ex - p[0], dy = a[1] + t * ey - p[1];
  *s = t;
  *d2 = dx * dx + dy * dy;
}

}  // namespace

void rasterize_triangle(const TexelTriangle& t, int width, int height, double reach,
                        const TexelVisitor& visit) {
  for (const P& p : t)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return;
  const double area =
      (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[1][1] - t[0][1]) * (t[2][0] - t[0][0]);
  if (!(std::abs(area) > 0) || width <= 0 || height <= 0) return;
  const double lo_x = std::min({t[0][0], t[1][0], t[2][0]}) - reach;
  const double hi_x = std::max({t[0][0], t[1][0], t[2][0]}) + reach;
  const double lo_y = std::min({t[0][1], t[1][1], t[2][1]}) - reach;
  const double hi_y = std::max({t[0][1], t[1][1], t[2][1]}) + reach;
  // Texel centres x + 0.5 in [lo, hi].
  const int x0 = static_cast<int>(std::max(0.0, std::ceil(lo_x - 0.5)));
  const int x1 = static_cast<int>(std::min(width - 1.0, std::floor(hi_x - 0.5)));
  const int y0 = static_cast<int>(std::max(0.0, std::ceil(lo_y - 0.5)));
  const int y1 = static_cast<int>(std::min(height - 1.0, std::floor(hi_y - 0.5)));
  const double reach2 = reach * reach;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const P c = {x + 0.5, y + 0.5};
      // Barycentrics from the edge functions (b_k: weight of corner k).
      double b[3];
      for (int k = 0; k < 3; ++k) {
        const P& a = t[(k + 1) % 3];
        const P& e = t[(k + 2) % 3];
        b[k] = ((e[0] - a[0]) * (c[1] - a[1]) - (e[1] - a[1]) * (c[0] - a[0])) / area;
      }
      if (b[0] >= 0 && b[1] >= 0 && b[2] >= 0) {
        visit(x, y, b[0], b[1], b[2], 0.0);
        continue;
      }
      if (reach <= 0) continue;
      // Outside: the closest point lies on one of the edges.
      double best = 1e300, bs = 0;
      int be = 0;
      for (int k = 0; k < 3; ++k) {
        double s, d2;
        closest_on_segment(t[k], t[(k + 1) % 3], c, &s, &d2);
        if (d2 < best) best = d2, bs = s, be = k;
      }
      if (best > reach2) continue;
      double w[3] = {0, 0, 0};
      w[be] = 1 - bs;
      w[(be + 1) % 3] = bs;
      visit(x, y, w[0], w[1], w[2], std::sqrt(best));
    }
  }
}

bool dilate_gutter(Image* image, std::vector<char>* painted_in, int passes,
                   ProgressTicker* ticker) {
  const int w = image->width, h = image->height;
  std::vector<char>& painted = *painted_in;
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<char> next = painted;
    bool grew = false;
    for (int y = 0; y < h; ++y) {
      if (ticker != nullptr && !ticker->tick()) return false;
      for (int x = 0; x < w; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + x;
        if (painted[i]) continue;
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
          const std::size_t j = static_cast<std::size_t>(ny[k]) * w + nx[k];
          if (!painted[j]) continue;
          std::memcpy(&image->rgba[4 * i], &image->rgba[4 * j], 4);
          next[i] = 1;
          grew = true;
          break;
        }
      }
    }
    painted.swap(next);
    if (!grew) break;
  }
  return true;
}

}  // namespace unfold::uvimage
