// Packing (atlas.h, stage 4), see pack.h. Footprints are kept as per-column row ranges: the
// lowest and highest texel row a chart's triangles touch in each texel column (conservative:
// exact y-extent of each triangle clipped to the column). Two packers share them: the skyline
// (per column, the first row above everything placed so far; holes under overhangs are given
// up), fast enough to bisect the scale, and the bitmap (a column-major occupancy bit grid),
// which also fills those holes and then raises the scale further.
#include "pack.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

namespace unfold::internal {
namespace {

constexpr int kEmpty = std::numeric_limits<int>::max();
constexpr std::size_t kBitmapMaxCharts = 4000;

double cross(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// Andrew's monotone chain.
std::vector<Vec2d> convex_hull(std::vector<Vec2d> p) {
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Vec2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// A chart rotated to its minimum-area bounding rectangle, moved to the origin.
struct Prepared {
  std::vector<Vec2d> p;
  double w = 0, h = 0;
  double cos = 1, sin = 0;  // rotation applied
  Vec2d shift{0, 0};        // then this translation
};

Prepared prepare(const PackChart& chart) {
  Prepared out;
  std::vector<Vec2d> used;
  for (const auto& t : chart.triangles)
    for (int v : t) used.push_back(chart.uv[v]);
  const std::vector<Vec2d> hull = convex_hull(used);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vec2d& a = hull[i];
    const Vec2d& b = hull[(i + 1) % hull.size()];
    const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
    if (!(len > 0)) continue;
    const double c = (b[0] - a[0]) / len, s = (b[1] - a[1]) / len;
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (const Vec2d& q : hull) {
      const double x = c * q[0] + s * q[1], y = -s * q[0] + c * q[1];
      lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
      lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
    }
    const double area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    if (area < best) {
      best = area;
      out.cos = c;
      out.sin = s;
    }
  }
  out.p.resize(chart.uv.size());
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (std::size_t v = 0; v < chart.uv.size(); ++v) {
    const Vec2d& q = chart.uv[v];
    out.p[v] = {out.cos * q[0] + out.sin * q[1], -out.sin * q[0] + out.cos * q[1]};
  }
  for (const Vec2d& q : used) {
    const Vec2d r{out.cos * q[0] + out.sin * q[1], -out.sin * q[0] + out.cos * q[1]};
    for (int d = 0; d < 2; ++d) lo[d] = std::min(lo[d], r[d]), hi[d] = std::max(hi[d], r[d]);
  }
  if (used.empty()) lo[0] = lo[1] = hi[0] = hi[1] = 0;
  out.shift = {-lo[0], -lo[1]};
  for (auto& q : out.p) q = {q[0] - lo[0], q[1] - lo[1]};
  out.w = hi[0] - lo[0];
  out.h = hi[1] - lo[1];
  return out;
}

// Texel-space position of a prepared point at scale s, turned by 90 degrees or not, with the
// raw footprint starting at (pad, pad).
Vec2d place_point(const Prepared& c, const Vec2d& p, double s, bool turned, int pad) {
  if (turned) return {(c.h - p[1]) * s + pad, p[0] * s + pad};
  return {p[0] * s + pad, p[1] * s + pad};
}

struct Footprint {
  int width = 0;                     // dilated columns
  std::vector<int> raw_bottom;       // per dilated column: lowest raw row (kEmpty if none)
  std::vector<int> raw_top;          // per dilated column: highest raw row (-1 if none)
  std::vector<int> dilated_bottom;   // per dilated column: lowest dilated row (kEmpty if none)
  std::vector<int> dilated_top;      // per dilated column: highest dilated row (-1 if none)
  int max_dilated_top = 0;
};

// A footprint wider than max_width columns (it cannot be placed) comes back empty with width
// max_width + 1: a needle chart turned the wrong way can be millions of texels long.
Footprint rasterise(const PackChart& chart, const Prepared& c, double s, bool turned, int pad, int max_width) {
  Footprint fp;
  const double w = (turned ? c.h : c.w) * s;
  if (!(std::floor(w) + 1 + 2 * pad <= max_width)) {
    fp.width = max_width + 1;
    return fp;
  }
  fp.width = static_cast<int>(std::floor(w)) + 1 + 2 * pad;
  std::vector<int>& raw_top = fp.raw_top;
  raw_top.assign(fp.width, -1);
  fp.raw_bottom.assign(fp.width, kEmpty);
  for (const auto& t : chart.triangles) {
    Vec2d q[3];
    for (int k = 0; k < 3; ++k) q[k] = place_point(c, c.p[t[k]], s, turned, pad);
    const double x0 = std::min({q[0][0], q[1][0], q[2][0]}), x1 = std::max({q[0][0], q[1][0], q[2][0]});
    const int c0 = std::max(0, static_cast<int>(std::floor(x0)));
    const int c1 = std::min(fp.width - 1, static_cast<int>(std::floor(x1)));
    for (int col = c0; col <= c1; ++col) {
      // y-extent of the triangle clipped to the strip col <= x <= col + 1.
      double ylo = 1e300, yhi = -1e300;
      for (int k = 0; k < 3; ++k) {
        const Vec2d& a = q[k];
        const Vec2d& b = q[(k + 1) % 3];
        if (a[0] >= col && a[0] <= col + 1) ylo = std::min(ylo, a[1]), yhi = std::max(yhi, a[1]);
        for (double x : {static_cast<double>(col), static_cast<double>(col + 1)}) {
          if ((a[0] - x) * (b[0] - x) < 0) {
            const double y = a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0]);
            ylo = std::min(ylo, y), yhi = std::max(yhi, y);
          }
        }
      }
      if (ylo > yhi) continue;
      fp.raw_bottom[col] = std::min(fp.raw_bottom[col], static_cast<int>(std::floor(ylo)));
      raw_top[col] = std::max(raw_top[col], static_cast<int>(std::floor(yhi)));
    }
  }
  // Dilation by pad texels (Chebyshev): a column's dilated top is the highest raw top within
  // pad columns, plus pad.
  fp.dilated_top.assign(fp.width, -1);
  fp.dilated_bottom.assign(fp.width, kEmpty);
  for (int col = 0; col < fp.width; ++col) {
    if (raw_top[col] < 0) continue;
    for (int j = std::max(0, col - pad); j <= std::min(fp.width - 1, col + pad); ++j) {
      fp.dilated_top[j] = std::max(fp.dilated_top[j], raw_top[col] + pad);
      fp.dilated_bottom[j] = std::min(fp.dilated_bottom[j], fp.raw_bottom[col] - pad);
    }
  }
  for (int v : fp.dilated_top) fp.max_dilated_top = std::max(fp.max_dilated_top, v);
  return fp;
}

// Column-major occupancy of the atlas: bit y of column x is set where a placed chart's dilated
// footprint lies.
class Occupancy {
 public:
  explicit Occupancy(int res)
      : res_(res), words_((res + 63) / 64), bits_(static_cast<std::size_t>(res) * words_, 0), floor_(res, 0) {}

  // The first clear row of column col (every row below it is set): no texel can go lower.
  int floor(int col) const { return floor_[col]; }

  // The first set row >= from in column col, or res when there is none.
  int next_set(int col, int from) const {
    if (from >= res_) return res_;
    const std::uint64_t* w = &bits_[static_cast<std::size_t>(col) * words_];
    int i = from >> 6;
    std::uint64_t word = w[i] & (~std::uint64_t{0} << (from & 63));
    for (;;) {
      if (word != 0) return std::min(res_, (i << 6) + __builtin_ctzll(word));
      if (++i >= words_) return res_;
      word = w[i];
    }
  }

  // Sets rows lo..hi (clipped to the atlas) of column col.
  void fill(int col, int lo, int hi) {
    lo = std::max(lo, 0);
    hi = std::min(hi, res_ - 1);
    std::uint64_t* w = &bits_[static_cast<std::size_t>(col) * words_];
    for (int y = lo; y <= hi;) {
      const int i = y >> 6, b = y & 63;
      const int n = std::min(64 - b, hi - y + 1);
      const std::uint64_t mask = (n == 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << n) - 1)) << b;
      w[i] |= mask;
      y += n;
    }
    int& f = floor_[col];
    while (f < res_ && ((w[f >> 6] >> (f & 63)) & 1)) ++f;
  }

 private:
  int res_, words_;
  std::vector<std::uint64_t> bits_;
  std::vector<int> floor_;
};

// The lowest row at which footprint fp placed at column x clears everything in occ (its raw
// texels off every placed dilated footprint), or kEmpty when there is none whose top stays below
// `top_limit` (the best top found so far: a higher placement cannot win).
int lowest_fit(const Occupancy& occ, const Footprint& fp, int x, int res, int top_limit) {
  int y = 0;
  for (int col = 0; col < fp.width; ++col)
    if (fp.raw_bottom[col] != kEmpty) y = std::max(y, occ.floor(x + col) - fp.raw_bottom[col]);
  // Columns are checked from the one that blocked last: it usually blocks again.
  int start = 0;
  for (;;) {
    if (y + fp.max_dilated_top >= top_limit || y + fp.max_dilated_top >= res) return kEmpty;
    bool clear = true;
    for (int k = 0; k < fp.width; ++k) {
      const int col = start + k < fp.width ? start + k : start + k - fp.width;
      if (fp.raw_bottom[col] == kEmpty) continue;
      const int lo = y + fp.raw_bottom[col], hi = y + fp.raw_top[col];
      const int n = occ.next_set(x + col, lo);
      if (n <= hi) {
        y = n - fp.raw_bottom[col] + 1;  // the first row at which this column clears that texel
        start = col;
        clear = false;
        break;
      }
    }
    if (clear) return y;
  }
}

struct Placement {
  bool turned = false;
  int x = 0, y = 0;
};

// Bitmap packing: places every chart at scale s where its dilated top is lowest (then lowest
// row, then lowest column), in the holes that earlier charts left as well as above them; false
// when something does not fit in res x res. Candidate columns are a quarter of the chart's
// width apart (every column costs several times the skyline's time for ~0.01 of efficiency).
bool try_pack_bitmap(const std::vector<PackChart>& charts, const std::vector<Prepared>& prep,
              const std::vector<int>& order, double s, int res, int pad, std::vector<Placement>* out) {
  Occupancy occ(res);
  out->assign(charts.size(), Placement{});
  for (int i : order) {
    int best_top = kEmpty, best_y = 0, best_x = 0;
    bool best_turned = false;
    Footprint best_fp;
    for (bool turned : {false, true}) {
      Footprint fp = rasterise(charts[i], prep[i], s, turned, pad, res);
      if (fp.width > res) continue;
      bool improved = false;
      const int stride = std::max(1, fp.width / 4);
      for (int x = 0; x + fp.width <= res; x += stride) {
        const int y = lowest_fit(occ, fp, x, res, best_top);
        if (y == kEmpty) continue;
        const int top = y + fp.max_dilated_top;
        if (top < best_top || (top == best_top && y < best_y)) {
          best_top = top, best_y = y, best_x = x, best_turned = turned;
          improved = true;
        }
      }
      if (improved) best_fp = std::move(fp);
    }
    if (best_top == kEmpty || best_top >= res) return false;
    for (int col = 0; col < best_fp.width; ++col)
      if (best_fp.dilated_top[col] >= 0)
        occ.fill(best_x + col, best_y + best_fp.dilated_bottom[col], best_y + best_fp.dilated_top[col]);
    (*out)[i] = {best_turned, best_x, best_y};
  }
  return true;
}

// Skyline packing: places every chart at scale s on the skyline of those placed before (holes
// under overhangs are given up); false when something does not fit in res x res. Fast: it
// finds the scale.
bool try_pack_skyline(const std::vector<PackChart>& charts, const std::vector<Prepared>& prep,
              const std::vector<int>& order, double s, int res, int pad, std::vector<Placement>* out) {
  std::vector<int> sky(res, 0);
  out->assign(charts.size(), Placement{});
  for (int i : order) {
    int best_top = kEmpty, best_y = 0, best_x = 0;
    bool best_turned = false;
    for (bool turned : {false, true}) {
      const Footprint fp = rasterise(charts[i], prep[i], s, turned, pad, res);
      if (fp.width > res) continue;
      const int max_dtop = fp.max_dilated_top;
      for (int x = 0; x + fp.width <= res; ++x) {
        int y = 0;
        for (int col = 0; col < fp.width; ++col) {
          if (fp.raw_bottom[col] == kEmpty) continue;
          y = std::max(y, sky[x + col] - fp.raw_bottom[col]);
        }
        const int top = y + max_dtop;
        if (top < best_top || (top == best_top && y < best_y)) {
          best_top = top, best_y = y, best_x = x, best_turned = turned;
        }
      }
    }
    if (best_top == kEmpty || best_top >= res) return false;
    const Footprint fp = rasterise(charts[i], prep[i], s, best_turned, pad, res);
    for (int col = 0; col < fp.width; ++col)
      if (fp.dilated_top[col] >= 0) sky[best_x + col] = std::max(sky[best_x + col], best_y + fp.dilated_top[col] + 1);
    (*out)[i] = {best_turned, best_x, best_y};
  }
  return true;
}

double triangle_area(const Vec2d& a, const Vec2d& b, const Vec2d& c) { return 0.5 * std::abs(cross(a, b, c)); }

}  // namespace

StatusOr<PackResult> pack_charts(const std::vector<PackChart>& charts, const PackingOptions& options) {
  PackResult result;
  const int res = options.resolution;
  std::vector<Prepared> prep;
  prep.reserve(charts.size());
  double area = 0;
  for (const auto& c : charts) {
    prep.push_back(prepare(c));
    for (const auto& t : c.triangles) area += triangle_area(c.uv[t[0]], c.uv[t[1]], c.uv[t[2]]);
  }
  if (charts.empty() || !(area > 0)) return SolverFailed("pack: the charts have no area");
  std::vector<int> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return std::max(prep[a].w, prep[a].h) * std::min(prep[a].w, prep[a].h) >
           std::max(prep[b].w, prep[b].h) * std::min(prep[b].w, prep[b].h);
  });

  std::vector<Placement> placement, best_placement;
  int pad = options.padding;
  double lo = 0, hi = 0;
  const double s_full = res / std::sqrt(area);  // the charts' area would fill the atlas
  for (;;) {
    // Bracket: lo fits, hi does not.
    double s = 0.8 * s_full;
    bool fits = try_pack_skyline(charts, prep, order, s, res, pad, &placement);
    if (fits) {
      lo = s;
      best_placement = placement;
      hi = s_full * 1.01;
    } else {
      hi = s;
      for (int k = 0; k < 30 && !fits; ++k) {
        s *= 0.75;
        fits = try_pack_skyline(charts, prep, order, s, res, pad, &placement);
        if (fits) {
          lo = s;
          best_placement = placement;
        } else {
          hi = s;
        }
      }
    }
    if (fits) break;
    if (pad == 0) return SolverFailed("pack: " + std::to_string(charts.size()) + " charts do not fit in " +
                                      std::to_string(res) + "x" + std::to_string(res) + " texels");
    pad /= 2;
    result.notes.push_back("padding reduced to " + std::to_string(pad) + " texels: " +
                           std::to_string(charts.size()) + " charts did not fit");
  }
  for (int it = 0; it < 10 && hi / lo > 1.002; ++it) {
    const double s = std::sqrt(lo * hi);
    if (try_pack_skyline(charts, prep, order, s, res, pad, &placement)) {
      lo = s;
      best_placement = placement;
    } else {
      hi = s;
    }
  }

  // The bitmap packer fills the skyline's holes: grow the scale from the skyline's while it
  // still fits (steps of 4%, then one bisection step). Its search walks every candidate column
  // up through the charts already placed, so it is left out for very many charts (the teapot's
  // 17,921 voxel charts took 4 minutes instead of 10 s).
  double fail = 0;
  for (int k = 0; k < 10 && charts.size() <= kBitmapMaxCharts; ++k) {
    const double s = lo * 1.04;
    if (!try_pack_bitmap(charts, prep, order, s, res, pad, &placement)) {
      fail = s;
      break;
    }
    lo = s;
    best_placement = placement;
  }
  if (fail > 0) {
    const double s = std::sqrt(lo * fail);
    if (try_pack_bitmap(charts, prep, order, s, res, pad, &placement)) {
      lo = s;
      best_placement = placement;
    }
  }

  result.padding = pad;
  result.uv.resize(charts.size());
  for (std::size_t i = 0; i < charts.size(); ++i) {
    const Placement& pl = best_placement[i];
    result.uv[i].resize(charts[i].uv.size());
    for (std::size_t v = 0; v < charts[i].uv.size(); ++v) {
      const Vec2d q = place_point(prep[i], prep[i].p[v], lo, pl.turned, pad);
      result.uv[i][v] = {std::clamp((q[0] + pl.x) / res, 0.0, 1.0), std::clamp((q[1] + pl.y) / res, 0.0, 1.0)};
    }
  }
  double packed = 0;
  for (std::size_t i = 0; i < charts.size(); ++i)
    for (const auto& t : charts[i].triangles)
      packed += triangle_area(result.uv[i][t[0]], result.uv[i][t[1]], result.uv[i][t[2]]);
  result.efficiency = packed;
  return result;
}

}  // namespace unfold::internal
