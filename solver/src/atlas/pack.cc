// Packing (atlas.h, stage 4), see pack.h. Footprints are per-column row intervals, built from
// one bit column per texel column (exact y-extent of each triangle clipped to the column, so
// conservative). Two packers share them: the bitmap (a column-major occupancy bit grid, holes
// and all) and, for very many charts, the skyline (per column, the first row above everything
// placed so far).
#include "atlas/pack.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "trace.h"

namespace unfold::internal {
namespace {

constexpr int kEmpty = std::numeric_limits<int>::max();
constexpr int kFar = 1 << 29;  // a row below which nothing lies: floor - kFar is never the max
constexpr std::size_t kBitmapMaxCharts = 4000;
// Up to kFewCharts (pack.h), the bitmap packer then tries every candidate column, and each chart
// also turned by kFewChartTurns - 1 angles in between its quarter turns.
constexpr int kFewChartTurns = 4;
constexpr int kEveryColumn = 1 << 20;  // as PackSearch::columns: a candidate at every column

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

// The minimum-area rectangle around a convex hull (rotating calipers: one side on a hull edge):
// its direction and side lengths.
struct MinRect {
  double cos = 1, sin = 0, w = 0, h = 0;
};

MinRect min_area_rect(const std::vector<Vec2d>& hull) {
  MinRect out;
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
      out = {c, s, hi[0] - lo[0], hi[1] - lo[1]};
    }
  }
  return out;
}

// A chart rotated to its minimum-area bounding rectangle (and possibly turned further, see
// kFewCharts), moved to the origin.
struct Prepared {
  std::vector<Vec2d> p;
  double w = 0, h = 0;
  double cos = 1, sin = 0;  // rotation applied
  Vec2d shift{0, 0};        // then this translation
};

// The points of the chart's triangles.
std::vector<Vec2d> used_points(const PackChart& chart) {
  std::vector<Vec2d> used;
  for (const auto& t : chart.triangles)
    for (int v : t) used.push_back(chart.uv[v]);
  return used;
}

// The chart rotated by its minimum-area rectangle's angle plus `turn` radians.
Prepared prepare(const PackChart& chart, const MinRect& rect, double turn) {
  Prepared out;
  const std::vector<Vec2d> used = used_points(chart);
  out.cos = rect.cos * std::cos(turn) - rect.sin * std::sin(turn);
  out.sin = rect.sin * std::cos(turn) + rect.cos * std::sin(turn);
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

// Footprint size in texels of a chart of extent (w, h) at scale s: the texel columns or rows
// its raw footprint can touch, plus the padding on both sides.
int texel_span(double w, double s, int pad) { return static_cast<int>(std::floor(w * s)) + 1 + 2 * pad; }

// Texel-space position of a prepared point at scale s, turned by rot x 90 degrees, with the
// raw footprint starting at (pad, pad). Half turns are exact mirrors of the footprint in its
// texel box (so rasterise mirrors rather than rasterising again).
Vec2d place_point(const Prepared& c, const Vec2d& p, double s, int rot, int pad) {
  switch (rot) {
    case 1: return {(c.h - p[1]) * s + pad, p[0] * s + pad};
    case 2: return {texel_span(c.w, s, pad) - (p[0] * s + pad), texel_span(c.h, s, pad) - (p[1] * s + pad)};
    case 3: return {texel_span(c.h, s, pad) - ((c.h - p[1]) * s + pad), texel_span(c.w, s, pad) - (p[0] * s + pad)};
    default: return {p[0] * s + pad, p[1] * s + pad};
  }
}

// Rows [lo, hi] of one texel column.
struct Interval {
  int lo, hi;
};

struct Footprint {
  int width = 0;                     // dilated columns
  // Per dilated column, as sorted disjoint row intervals: the texels the chart's triangles touch
  // (raw) and those within the padding of them (dilated). Holes stay holes: a ring's inside is
  // free for smaller charts. Column col's intervals are [begin[col], begin[col + 1]).
  std::vector<int> raw_begin, dilated_begin;
  std::vector<Interval> raw, dilated;
  // Envelopes (the skyline packer's view): lowest and highest row per column.
  std::vector<int> raw_bottom;       // kEmpty if none
  std::vector<int> raw_bottom_or_far;  // the same, kFar where none (lowest_fit's branch-free bound)
  std::vector<int> dilated_top;      // -1 if none
  int max_dilated_top = 0;
};

// The first bit at or after `from` in w (nw words) that is set (or clear, set = false), or
// 64 nw when there is none.
int next_bit(const std::uint64_t* w, int nw, int from, bool set) {
  if (from >= 64 * nw) return 64 * nw;
  int i = from >> 6;
  std::uint64_t word = (set ? w[i] : ~w[i]) & (~std::uint64_t{0} << (from & 63));
  for (;;) {
    if (word != 0) return (i << 6) + __builtin_ctzll(word);
    if (++i >= nw) return 64 * nw;
    word = set ? w[i] : ~w[i];
  }
}

// Sets bits lo..hi of w.
void set_bits(std::uint64_t* w, int lo, int hi) {
  for (int y = lo; y <= hi;) {
    const int i = y >> 6, b = y & 63;
    const int n = std::min(64 - b, hi - y + 1);
    w[i] |= (n == 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << n) - 1)) << b;
    y += n;
  }
}

// Appends the runs of set bits of one column (nw words) to out as row intervals grown by
// `grow` rows on each side, merged with the last one (from index `first` on) where they touch.
void append_runs(const std::uint64_t* w, int nw, int grow, std::vector<Interval>* out, std::size_t first) {
  const int end = 64 * nw;
  for (int y = next_bit(w, nw, 0, true); y < end;) {
    const int z = next_bit(w, nw, y, false);
    const Interval iv{y - grow, z - 1 + grow};
    if (out->size() > first && iv.lo <= out->back().hi + 1) {
      out->back().hi = std::max(out->back().hi, iv.hi);
    } else {
      out->push_back(iv);
    }
    y = next_bit(w, nw, z, true);
  }
}

// The skyline's view of a footprint from its intervals: lowest raw row and highest dilated row
// per column.
void set_envelopes(Footprint* fp) {
  fp->raw_bottom.assign(fp->width, kEmpty);
  fp->raw_bottom_or_far.assign(fp->width, kFar);
  fp->dilated_top.assign(fp->width, -1);
  fp->max_dilated_top = 0;
  for (int col = 0; col < fp->width; ++col) {
    if (fp->raw_begin[col] < fp->raw_begin[col + 1])
      fp->raw_bottom[col] = fp->raw_bottom_or_far[col] = fp->raw[fp->raw_begin[col]].lo;
    if (fp->dilated_begin[col] < fp->dilated_begin[col + 1]) {
      fp->dilated_top[col] = fp->dilated[fp->dilated_begin[col + 1] - 1].hi;
      fp->max_dilated_top = std::max(fp->max_dilated_top, fp->dilated_top[col]);
    }
  }
}

// A footprint wider or taller than max_width texels (it cannot be placed) comes back empty with
// width max_width + 1: a needle chart turned the wrong way can be millions of texels long. So
// does one cancelled through `ticker` (ticked per triangle and texel column: at 16384 texels a
// large chart's dilation alone is half a billion word operations).
Footprint rasterise(const PackChart& chart, const Prepared& c, double s, int rot, int pad, int max_width,
                    ProgressTicker* ticker) {
  Footprint fp;
  auto cancelled = [&] {
    fp = Footprint();
    fp.width = max_width + 1;
    return fp;
  };
  const double w = (rot % 2 ? c.h : c.w) * s, h = (rot % 2 ? c.w : c.h) * s;
  if (!(std::floor(w) + 1 + 2 * pad <= max_width) || !(std::floor(h) + 1 + 2 * pad <= max_width)) {
    fp.width = max_width + 1;
    return fp;
  }
  fp.width = texel_span(rot % 2 ? c.h : c.w, s, pad);
  const int height = texel_span(rot % 2 ? c.w : c.h, s, pad);
  const int nw = (height + 63) / 64;
  // Raw texels as one bit column per texel column.
  std::vector<std::uint64_t> bits(static_cast<std::size_t>(fp.width) * nw, 0);
  auto set_rows = [&](int col, int lo, int hi) {
    set_bits(&bits[static_cast<std::size_t>(col) * nw], std::max(lo, 0), std::min(hi, height - 1));
  };
  std::vector<Vec2d> placed(c.p.size());
  for (std::size_t v = 0; v < c.p.size(); ++v) placed[v] = place_point(c, c.p[v], s, rot, pad);
  for (const auto& t : chart.triangles) {
    if (!ticker->tick()) return cancelled();
    const Vec2d q[3] = {placed[t[0]], placed[t[1]], placed[t[2]]};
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
      set_rows(col, static_cast<int>(std::floor(ylo)), static_cast<int>(std::floor(yhi)));
    }
  }
  fp.raw_begin.assign(fp.width + 1, 0);
  for (int col = 0; col < fp.width; ++col) {
    if (!ticker->tick()) return cancelled();
    append_runs(&bits[static_cast<std::size_t>(col) * nw], nw, 0, &fp.raw, fp.raw.size());
    fp.raw_begin[col + 1] = static_cast<int>(fp.raw.size());
  }
  // Dilation by pad texels (Chebyshev): the columns within pad OR-ed, every run grown by pad.
  fp.dilated_begin.assign(fp.width + 1, 0);
  std::vector<std::uint64_t> wide(nw);
  for (int col = 0; col < fp.width; ++col) {
    if (!ticker->tick()) return cancelled();
    std::fill(wide.begin(), wide.end(), 0);
    for (int j = std::max(0, col - pad); j <= std::min(fp.width - 1, col + pad); ++j)
      for (int i = 0; i < nw; ++i) wide[i] |= bits[static_cast<std::size_t>(j) * nw + i];
    append_runs(wide.data(), nw, pad, &fp.dilated, fp.dilated.size());
    fp.dilated_begin[col + 1] = static_cast<int>(fp.dilated.size());
  }
  set_envelopes(&fp);
  return fp;
}

// The footprint turned by a half turn: columns and rows mirrored in the footprint's texel box
// (place_point's rot + 2).
Footprint half_turn(const Footprint& fp, int height) {
  Footprint out;
  out.width = fp.width;
  if (fp.raw_begin.empty()) return out;
  auto mirror = [&](const std::vector<int>& begin, const std::vector<Interval>& in, std::vector<int>* out_begin,
                    std::vector<Interval>* out_iv) {
    out_begin->assign(fp.width + 1, 0);
    out_iv->reserve(in.size());
    for (int col = 0; col < fp.width; ++col) {
      const int src = fp.width - 1 - col;
      for (int k = begin[src + 1] - 1; k >= begin[src]; --k) out_iv->push_back({height - 1 - in[k].hi, height - 1 - in[k].lo});
      (*out_begin)[col + 1] = static_cast<int>(out_iv->size());
    }
  };
  mirror(fp.raw_begin, fp.raw, &out.raw_begin, &out.raw);
  mirror(fp.dilated_begin, fp.dilated, &out.dilated_begin, &out.dilated);
  set_envelopes(&out);
  return out;
}

// Column-major occupancy of the atlas: bit y of column x is set where a placed chart's dilated
// footprint lies.
class Occupancy {
 public:
  explicit Occupancy(int res)
      : res_(res), words_((res + 63) / 64), bits_(static_cast<std::size_t>(res) * words_, 0), floor_(res, 0) {}

  // The first clear row of column col (every row below it is set): no texel can go lower.
  int floor(int col) const { return floor_[col]; }
  const int* floors() const { return floor_.data(); }

  // The first set row in from..to (to < res) of column col, or to + 1 when there is none.
  int first_set(int col, int from, int to) const {
    const std::uint64_t* w = &bits_[static_cast<std::size_t>(col) * words_];
    int i = from >> 6;
    const int last = to >> 6;
    std::uint64_t word = w[i] & (~std::uint64_t{0} << (from & 63));
    for (;;) {
      if (word != 0) {
        const int y = (i << 6) + __builtin_ctzll(word);
        return y <= to ? y : to + 1;
      }
      if (++i > last) return to + 1;
      word = w[i];
    }
  }

  // The first clear row >= from of column col, or res when there is none.
  int first_clear(int col, int from) const {
    return std::min(res_, next_bit(&bits_[static_cast<std::size_t>(col) * words_], words_, from, false));
  }

  // Sets rows lo..hi (clipped to the atlas) of column col.
  void fill(int col, int lo, int hi) {
    std::uint64_t* w = &bits_[static_cast<std::size_t>(col) * words_];
    set_bits(w, std::max(lo, 0), std::min(hi, res_ - 1));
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
  const int* floor = occ.floors() + x;
  const int* bottom = fp.raw_bottom_or_far.data();
  for (int col = 0; col < fp.width; ++col) y = std::max(y, floor[col] - bottom[col]);
  // Columns are checked from the one that blocked last: it usually blocks again.
  int start = 0;
  for (;;) {
    if (y + fp.max_dilated_top >= top_limit || y + fp.max_dilated_top >= res) return kEmpty;
    bool clear = true;
    for (int k = 0; k < fp.width && clear; ++k) {
      const int col = start + k < fp.width ? start + k : start + k - fp.width;
      for (int i = fp.raw_begin[col]; i < fp.raw_begin[col + 1]; ++i) {
        const Interval& iv = fp.raw[i];
        const int n = occ.first_set(x + col, y + iv.lo, y + iv.hi);
        if (n <= y + iv.hi) {
          // Every row up to the end of that texel's run conflicts: past it.
          y = occ.first_clear(x + col, n) - iv.lo;
          start = col;
          clear = false;
          break;
        }
      }
    }
    if (clear) return y;
  }
}

struct Placement {
  int turn = 0;  // which of the chart's Prepared orientations
  int rot = 0;   // then quarter turns
  int x = 0, y = 0;
};

// Bitmap packing: places every chart at scale s where its dilated top is lowest (then lowest
// row, then lowest column), in the holes that earlier charts left as well as above them; false
// when something does not fit in res x res. Candidate columns are an eighth of the chart's
// width apart.
// Per chart, its footprints in the 4 quarter turns of each of its orientations (4 k + rot) at
// one scale and padding, made when first asked for (a packing that fails stops early; its
// retries at the same scale reuse them).
class FootprintCache {
 public:
  FootprintCache(const std::vector<PackChart>& charts, const std::vector<std::vector<Prepared>>& prep, int res,
                 ProgressTicker* ticker)
      : charts_(charts), prep_(prep), res_(res), ticker_(ticker) {}
  // Footprints at scale s with gutter pad, in the first `turns` orientations of each chart.
  void set_scale(double s, int pad, int turns) {
    if (s == s_ && pad == pad_ && turns == turns_) return;
    s_ = s, pad_ = pad, turns_ = turns;
    made_.assign(charts_.size(), 0);
    fps_.resize(charts_.size());
  }
  const std::vector<Footprint>& get(int i) {
    if (made_[i]) return fps_[i];
    std::vector<Footprint>& fps = fps_[i];
    fps.resize(4 * std::min<std::size_t>(turns_, prep_[i].size()));
    for (std::size_t k = 0; k < fps.size(); ++k) {
      const Prepared& c = prep_[i][k / 4];
      const int rot = static_cast<int>(k % 4);
      if (rot < 2 || fps[k - 2].width > res_)
        fps[k] = rot < 2 ? rasterise(charts_[i], c, s_, rot, pad_, res_, ticker_) : fps[k - 2];
      else
        fps[k] = half_turn(fps[k - 2], texel_span(rot == 2 ? c.h : c.w, s_, pad_));
    }
    // (A footprint cut short by a cancel is not kept: the packing stops anyway.)
    made_[i] = ticker_->cancelled() ? 0 : 1;
    return fps;
  }

 private:
  const std::vector<PackChart>& charts_;
  const std::vector<std::vector<Prepared>>& prep_;
  const int res_;
  ProgressTicker* ticker_;
  double s_ = -1;
  int pad_ = -1, turns_ = 1;
  std::vector<char> made_;
  std::vector<std::vector<Footprint>> fps_;
};

// False (failed -1) when cancelled through `ticker`, ticked per candidate column.
bool try_pack_bitmap(FootprintCache* cache, const std::vector<int>& order, double s, int res, int pad,
                     int turns, int columns, std::vector<Placement>* out, int* failed, ProgressTicker* ticker) {
  TraceTimer trace("pack bitmap");
  Occupancy occ(res);
  out->assign(order.size(), Placement{});
  cache->set_scale(s, pad, turns);
  for (int i : order) {
    int best_top = kEmpty, best_y = 0, best_x = 0;
    int best_k = 0;
    const std::vector<Footprint>& fps = cache->get(i);
    auto consider = [&](int k, int x) {
      const int y = lowest_fit(occ, fps[k], x, res, best_top);
      if (y == kEmpty) return;
      const int top = y + fps[k].max_dilated_top;
      if (top < best_top || (top == best_top && y < best_y)) best_top = top, best_y = y, best_x = x, best_k = k;
    };
    // Candidate columns `columns` per chart width, in every orientation.
    for (int k = 0; k < static_cast<int>(fps.size()); ++k) {
      if (fps[k].width > res) continue;
      const int stride = std::max(1, fps[k].width / columns);
      for (int x = 0; x + fps[k].width <= res; x += stride) {
        if (!ticker->tick()) return false;
        consider(k, x);
      }
    }
    if (ticker->cancelled()) return false;
    const Footprint& best_fp = fps[best_k];
    if (best_top == kEmpty || best_top >= res) {
      *failed = i;
      return false;
    }
    for (int col = 0; col < best_fp.width; ++col)
      for (int k = best_fp.dilated_begin[col]; k < best_fp.dilated_begin[col + 1]; ++k)
        occ.fill(best_x + col, best_y + best_fp.dilated[k].lo, best_y + best_fp.dilated[k].hi);
    (*out)[i] = {best_k / 4, best_k % 4, best_x, best_y};
  }
  return true;
}

// Skyline packing: places every chart at scale s on the skyline of those placed before (holes
// under overhangs are given up); false when something does not fit in res x res. Fast: it
// finds the scale.
bool try_pack_skyline(const std::vector<PackChart>& charts, const std::vector<std::vector<Prepared>>& prep,
              const std::vector<int>& order, double s, int res, int pad, std::vector<Placement>* out, int* failed,
              ProgressTicker* ticker) {
  TraceTimer trace("pack skyline");
  std::vector<int> sky(res, 0);
  out->assign(charts.size(), Placement{});
  for (int i : order) {
    int best_top = kEmpty, best_y = 0, best_x = 0;
    int best_rot = 0;
    for (int rot : {0, 1}) {
      const Footprint fp = rasterise(charts[i], prep[i][0], s, rot, pad, res, ticker);
      if (ticker->cancelled()) return false;
      if (fp.width > res) continue;
      const int max_dtop = fp.max_dilated_top;
      for (int x = 0; x + fp.width <= res; ++x) {
        if (!ticker->tick()) return false;
        int y = 0;
        for (int col = 0; col < fp.width; ++col) {
          if (fp.raw_bottom[col] == kEmpty) continue;
          y = std::max(y, sky[x + col] - fp.raw_bottom[col]);
        }
        const int top = y + max_dtop;
        if (top < best_top || (top == best_top && y < best_y)) {
          best_top = top, best_y = y, best_x = x, best_rot = rot;
        }
      }
    }
    if (best_top == kEmpty || best_top >= res) {
      *failed = i;
      return false;
    }
    const Footprint fp = rasterise(charts[i], prep[i][0], s, best_rot, pad, res, ticker);
    if (ticker->cancelled()) return false;
    for (int col = 0; col < fp.width; ++col)
      if (fp.dilated_top[col] >= 0) sky[best_x + col] = std::max(sky[best_x + col], best_y + fp.dilated_top[col] + 1);
    (*out)[i] = {0, best_rot, best_x, best_y};
  }
  return true;
}

double triangle_area(const Vec2d& a, const Vec2d& b, const Vec2d& c) { return 0.5 * std::abs(cross(a, b, c)); }

}  // namespace

ChartAxis chart_axis(const std::vector<Vec2d>& uv) {
  const MinRect rect = min_area_rect(convex_hull(uv));
  ChartAxis out;
  out.length = std::max(rect.w, rect.h);
  out.width = std::min(rect.w, rect.h);
  // The rectangle's x axis is (cos, sin); its y axis (-sin, cos).
  out.dir = rect.w >= rect.h ? Vec2d{rect.cos, rect.sin} : Vec2d{-rect.sin, rect.cos};
  return out;
}

double packed_extent(const std::vector<Vec2d>& uv) { return chart_axis(uv).length; }

StatusOr<PackResult> pack_charts(const std::vector<PackChart>& charts, const PackingOptions& options,
                                 const PackSearch& search, const ProgressCallback& progress) {
  ProgressTicker ticker(progress, Stage::kPacking);
  if (!ticker.begin()) return Cancelled("cancelled while packing");
  const double scale_hint = search.scale_hint;
  const int retries = search.retries;
  PackResult result;
  const int res = options.resolution;
  // Per chart its orientations: the minimum-area rectangle's, and for few charts also turned by
  // kFewChartTurns steps in between its quarter turns.
  const int turns = charts.size() <= kFewCharts ? kFewChartTurns : 1;
  std::vector<std::vector<Prepared>> prep(charts.size());
  double area = 0;
  for (std::size_t i = 0; i < charts.size(); ++i) {
    const PackChart& c = charts[i];
    const MinRect rect = min_area_rect(convex_hull(used_points(c)));
    for (int t = 0; t < turns; ++t) prep[i].push_back(prepare(c, rect, 0.5 * M_PI * t / turns));
    for (const auto& t : c.triangles) area += triangle_area(c.uv[t[0]], c.uv[t[1]], c.uv[t[2]]);
  }
  if (charts.empty() || !(area > 0)) return SolverFailed("pack: the charts have no area");
  std::vector<int> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return prep[a][0].w * prep[a][0].h > prep[b][0].w * prep[b][0].h;
  });

  // The bitmap packer (holes used) up to kBitmapMaxCharts, the skyline beyond: the bitmap's
  // search walks every candidate column up through the charts already placed (the teapot's
  // 17,921 voxel charts took 4 minutes instead of 10 s).
  const bool bitmap = charts.size() <= kBitmapMaxCharts;
  // A chart that does not fit is moved to the front of the order and the packing tried again
  // (up to `retries` times per scale, above the scale first found to fit; the order is kept for
  // the later scales): a greedy packer fails on the charts it places last, when only scattered
  // room is left.
  FootprintCache cache(charts, prep, res, &ticker);
  int turns_in_use = 1, columns = search.columns;
  auto try_pack = [&](double s, int pad, std::vector<Placement>* out, int tries_left) {
    for (int attempt = 0;; ++attempt) {
      int failed = -1;
      if (bitmap ? try_pack_bitmap(&cache, order, s, res, pad, turns_in_use, columns, out, &failed, &ticker)
                 : try_pack_skyline(charts, prep, order, s, res, pad, out, &failed, &ticker))
        return true;
      if (ticker.cancelled()) return false;
      // (A chart that fails first in the order fails whatever comes after it.)
      if (attempt >= tries_left || failed < 0 || failed == order.front()) return false;
      auto it = std::find(order.begin(), order.end(), failed);
      std::rotate(order.begin(), it, it + 1);
    }
  };
  std::vector<Placement> placement, best_placement;
  int pad = options.padding;
  double lo = 0, hi = 0;
  const double s_full = res / std::sqrt(area);  // the charts' area would fill the atlas
  for (;;) {
    // Bracket: lo fits, hi does not (nothing fits at s_full: gutters and rounding take room).
    // From a hint (the scale of a packing of nearly the same charts), within 4% of it (2% with
    // retries, which cost more per scale).
    double s = 0.72 * s_full, shrink = 0.8;
    hi = s_full;
    bool fits = false;
    if (scale_hint > 0 && scale_hint < s_full && pad == options.padding) {
      s = scale_hint;
      shrink = retries > 0 ? 0.98 : 0.96;
      if (try_pack(s, pad, &placement, 0)) {
        lo = s;
        best_placement = placement;
        fits = true;
        for (double up = s / shrink; up < s_full; up /= shrink) {
          if (!try_pack(up, pad, &placement, retries)) {
            hi = up;
            break;
          }
          lo = up;
          best_placement = placement;
        }
        break;
      }
      hi = s;
      s *= shrink;
    }
    for (int k = 0; k < 40 && !fits && !ticker.cancelled(); ++k, s *= shrink) {
      fits = try_pack(s, pad, &placement, 0);
      if (fits) {
        lo = s;
        best_placement = placement;
      } else {
        hi = s;
      }
    }
    if (ticker.cancelled()) return Cancelled("cancelled while packing");
    if (fits) break;
    if (pad == 0) return SolverFailed("pack: " + std::to_string(charts.size()) + " charts do not fit in " +
                                      std::to_string(res) + "x" + std::to_string(res) + " texels");
    pad /= 2;
    result.notes.push_back("padding reduced to " + std::to_string(pad) + " texels: " +
                           std::to_string(charts.size()) + " charts did not fit");
  }
  // Bisection to search.precision (greedy packing is not monotone in the scale: lo is a scale
  // that fitted).
  for (int it = 0; it < 10 && hi / lo > search.precision; ++it) {
    if (ticker.cancelled()) break;
    const double s = std::sqrt(lo * hi);
    if (try_pack(s, pad, &placement, retries)) {
      lo = s;
      best_placement = placement;
    } else {
      hi = s;
    }
  }
  // Few charts: every candidate column, then the orientations in between the quarter turns as
  // well, tried at scales above the one found while either fits. Only gains are kept: with more
  // choices the greedy also makes other mistakes (the closed meshes at padding 1 with both from
  // the start: icosphere 0.580 -> 0.663, torus 0.331 -> 0.349, but double-torus 0.541 ->
  // 0.504, bob_small 0.551 -> 0.534).
  // (Only in a dense packing, PackSearch::retries > 0: the atlas' last one. In all the trial
  // packings too, 2CylinderEngine, 29 meshes of few charts, took 25 s instead of 8.)
  if (turns > 1 && bitmap && retries > 0) {
    for (double s = lo * search.precision; s < s_full && !ticker.cancelled(); s *= search.precision) {
      bool fits = false;
      for (int t : {1, turns}) {
        turns_in_use = t, columns = kEveryColumn;
        if ((fits = try_pack(s, pad, &placement, 0))) break;
      }
      if (!fits) break;
      lo = s;
      best_placement = placement;
    }
  }

  if (ticker.cancelled()) return Cancelled("cancelled while packing");
  if (trace_enabled()) {
    double raw = 0, dil = 0;
    for (std::size_t i = 0; i < charts.size(); ++i) {
      const Footprint fp = rasterise(charts[i], prep[i][0], lo, 0, pad, res, &ticker);
      for (const auto& iv : fp.raw) raw += iv.hi - iv.lo + 1;
      for (const auto& iv : fp.dilated) dil += iv.hi - iv.lo + 1;
    }
    const double uv_area = area * lo * lo;
    std::fprintf(stderr, "[unfold] pack: %zu charts, uv %.3f raw %.3f dilated %.3f of the atlas\n", charts.size(),
                 uv_area / res / res, raw / res / res, dil / res / res);
  }
  result.padding = pad;
  // The layout in texels, and the box around the charts' triangles.
  result.uv.resize(charts.size());
  double box_lo[2] = {1e300, 1e300}, box_hi[2] = {-1e300, -1e300};
  for (std::size_t i = 0; i < charts.size(); ++i) {
    const Placement& pl = best_placement[i];
    result.uv[i].resize(charts[i].uv.size());
    for (std::size_t v = 0; v < charts[i].uv.size(); ++v) {
      const Prepared& c = prep[i][pl.turn];
      const Vec2d q = place_point(c, c.p[v], lo, pl.rot, pad);
      result.uv[i][v] = {q[0] + pl.x, q[1] + pl.y};
    }
    for (const auto& t : charts[i].triangles)
      for (int v : t)
        for (int d = 0; d < 2; ++d)
          box_lo[d] = std::min(box_lo[d], result.uv[i][v][d]), box_hi[d] = std::max(box_hi[d], result.uv[i][v][d]);
  }
  // Scaled up about that box until it just fits within the border of pad texels: the scale is
  // only found to search.precision and the greedy's last row rarely reaches across, so a strip
  // is left at the top or the right. Every gap grows by the same factor (>= 1: the packed
  // triangles lie within pad texels of the border), so none gets narrower than the padding.
  const double extent = std::max(box_hi[0] - box_lo[0], box_hi[1] - box_lo[1]);
  result.fit_scale = extent > 0 ? std::max(1.0, (res - 2.0 * pad) / extent) : 1.0;
  for (auto& chart_uv : result.uv)
    for (Vec2d& q : chart_uv)
      for (int d = 0; d < 2; ++d)
        q[d] = std::clamp((pad + (q[d] - box_lo[d]) * result.fit_scale) / res, 0.0, 1.0);
  double packed = 0, density_min = std::numeric_limits<double>::infinity(), density_max = 0;
  for (std::size_t i = 0; i < charts.size(); ++i) {
    double chart_packed = 0;
    for (const auto& t : charts[i].triangles)
      chart_packed += triangle_area(result.uv[i][t[0]], result.uv[i][t[1]], result.uv[i][t[2]]);
    packed += chart_packed;
    if (charts[i].area_3d > 0 && chart_packed > 0) {
      const double density = std::sqrt(chart_packed / charts[i].area_3d);
      density_min = std::min(density_min, density), density_max = std::max(density_max, density);
    }
  }
  result.efficiency = packed;
  result.texel_density_spread = density_max > 0 ? density_max / density_min : 0;
  result.texels_per_unit = lo;
  return result;
}

}  // namespace unfold::internal
