// The overlap test of uv_overlaps.h: a separating-axis narrow phase (six edge lines) under a
// hierarchy of uniform grids (moved here from metrics.cc, which shares it with layout_defects.cc).
#include "metrics/uv_overlaps.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "metrics/orient2d.h"

namespace unfold::internal {
namespace {

// A UV triangle has no interior (for the tolerant test) below this relative area.
constexpr double kDegenerateUv = 1e-14;
// Penetration depth, relative to the larger triangle of a pair, still treated as touching.
constexpr double kTouchEps = 1e-9;

Vec2d sub2(const Vec2d& a, const Vec2d& b) { return {a[0] - b[0], a[1] - b[1]}; }
double cross2(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }
// sqrt, not std::hypot (several times slower, and called per edge test): the lengths only scale
// tolerances, and UV coordinates do not overflow their squares.
double norm2(const Vec2d& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1]); }
bool finite2(const Vec2d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); }
double signed_area2(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
}

struct UvTri {
  Vec2d p[3];  // counter-clockwise
  double lo[2], hi[2];
  double size;  // longest edge
  int face;
  int twin;
  int index;  // into the caller's triangles
};

// True when all three points lie on the closed outer side of the directed line a->b (the
// triangle with a->b as a counter-clockwise edge is on its left), up to `tol` (a distance).
bool separates(const Vec2d& a, const Vec2d& b, const Vec2d* q, double tol) {
  const Vec2d ab = sub2(b, a);
  const double t = tol * norm2(ab);
  for (int i = 0; i < 3; ++i) {
    if (cross2(ab, sub2(q[i], a)) > t) return false;
  }
  return true;
}

// Exact-up-to-epsilon test: do the interiors of two counter-clockwise triangles intersect?
// For convex polygons a weakly separating line, if any, can be taken along an edge of one of
// them, so six edge tests decide. Shared vertices give orientations of exactly zero, so
// neighbours that only share an edge or vertex are separated, while a folded neighbour is not.
// uv_rounding: the coordinate error of the UVs (stored as floats); penetrations a few times that
// deep cannot be told from touching.
bool interiors_overlap(const UvTri& s, const UvTri& t, double uv_rounding) {
  const double tol = std::max(kTouchEps * std::max(s.size, t.size), 4 * uv_rounding);
  for (int i = 0; i < 3; ++i) {
    if (separates(s.p[i], s.p[(i + 1) % 3], t.p, tol)) return false;
    if (separates(t.p[i], t.p[(i + 1) % 3], s.p, tol)) return false;
  }
  return true;
}

// The same with exact signs: all three points on the closed outer side of a->b.
bool separates_exactly(const Vec2d& a, const Vec2d& b, const Vec2d* q) {
  for (int i = 0; i < 3; ++i)
    if (orient2d_sign(a, b, q[i]) > 0) return false;
  return true;
}

bool interiors_overlap_exactly(const UvTri& s, const UvTri& t) {
  for (int i = 0; i < 3; ++i) {
    if (separates_exactly(s.p[i], s.p[(i + 1) % 3], t.p)) return false;
    if (separates_exactly(t.p[i], t.p[(i + 1) % 3], s.p)) return false;
  }
  return true;
}

// The broad phase over `ts` (boxes inflated by `margin`): calls hit(s, t) for every pair whose
// boxes overlap with positive extent, once, unless skip(s, t).
template <class Skip, class Hit>
void for_each_close_pair(std::vector<UvTri> ts, double margin, Skip skip, Hit hit) {
  for (UvTri& u : ts)
    for (int d = 0; d < 2; ++d) u.lo[d] -= margin, u.hi[d] += margin;
  const std::size_t n = ts.size();
  if (n < 2) return;

  // Broad phase: a hierarchy of uniform grids. A triangle whose bounding box has extent e
  // (larger side) lives on the level L whose cell size c0 * 2^L is the first >= e, so it is
  // registered in at most 2 x 2 cells. One flat grid cannot serve layouts whose triangle sizes
  // span orders of magnitude (LSCM on long or sack-like discs): the small triangles would pile
  // into a few cells and the pair test would turn quadratic. A triangle then looks for partners
  // on its own level and every coarser occupied one; each pair is tested exactly once.
  double lo[2] = {ts[0].lo[0], ts[0].lo[1]}, hi[2] = {ts[0].hi[0], ts[0].hi[1]};
  double min_extent = std::numeric_limits<double>::infinity();
  for (const UvTri& t : ts) {
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], t.lo[d]);
      hi[d] = std::max(hi[d], t.hi[d]);
    }
    min_extent = std::min(min_extent, std::max(t.hi[0] - t.lo[0], t.hi[1] - t.lo[1]));
  }
  // Cell coordinates stay below 2^kAxisBits + 2 on every level, so (level, x, y) packs into
  // 64 bits; triangles smaller than domain / 2^kAxisBits share the finest level.
  constexpr int kAxisBits = 28;
  const double domain = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  const double c0 = std::max(min_extent, std::ldexp(domain, -kAxisBits));
  if (!(c0 > 0) || !std::isfinite(c0) || !std::isfinite(domain)) return;
  constexpr int kMaxLevels = 40;
  double cell_size[kMaxLevels], inv_size[kMaxLevels];
  for (int l = 0; l < kMaxLevels; ++l) {
    cell_size[l] = std::ldexp(c0, l);
    inv_size[l] = 1.0 / cell_size[l];
  }
  auto cell_of = [&](double x, double origin, int level) {
    return static_cast<std::uint64_t>(std::max(0.0, std::floor((x - origin) * inv_size[level])));
  };
  auto pack = [](int level, std::uint64_t x, std::uint64_t y) {
    return (static_cast<std::uint64_t>(level) << 58) | (x << 29) | y;
  };

  std::vector<int> level(n);
  std::uint64_t occupied = 0;  // bit l: level l has triangles
  struct Entry {
    std::uint64_t key;
    std::uint32_t tri;
  };
  std::vector<Entry> entries;
  entries.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const UvTri& t = ts[i];
    const double e = std::max(t.hi[0] - t.lo[0], t.hi[1] - t.lo[1]);
    int l = 0;
    while (l + 1 < kMaxLevels && cell_size[l] < e) ++l;
    level[i] = l;
    occupied |= std::uint64_t{1} << l;
    const std::uint64_t x0 = cell_of(t.lo[0], lo[0], l), x1 = cell_of(t.hi[0], lo[0], l);
    const std::uint64_t y0 = cell_of(t.lo[1], lo[1], l), y1 = cell_of(t.hi[1], lo[1], l);
    for (std::uint64_t y = y0; y <= y1; ++y)
      for (std::uint64_t x = x0; x <= x1; ++x)
        entries.push_back(Entry{pack(l, x, y), static_cast<std::uint32_t>(i)});
  }
  // In (key, tri) order: the entries were made in tri order, so a stable sort by key alone,
  // here a least-significant-digit radix sort (16-bit digits, a digit that every key shares
  // skipped). On the 1M-face disc of bench/large_meshes.sh std::sort with a comparator took
  // about 0.3 s of the overlap test's 1.0 s, the radix sort 0.06 s (UNFOLD_TRACE, loaded machine).
  {
    std::vector<Entry> buffer(entries.size());
    std::vector<std::size_t> count(std::size_t{1} << 16);
    for (int shift = 0; shift < 64; shift += 16) {
      std::fill(count.begin(), count.end(), 0);
      for (const Entry& e : entries) ++count[(e.key >> shift) & 0xffff];
      if (count[(entries.front().key >> shift) & 0xffff] == entries.size()) continue;  // one digit
      std::size_t sum = 0;
      for (std::size_t& c : count) {
        const std::size_t here = c;
        c = sum;
        sum += here;
      }
      for (const Entry& e : entries) buffer[count[(e.key >> shift) & 0xffff]++] = e;
      entries.swap(buffer);
    }
  }

  // Cells in CSR order plus an open-addressing hash table key -> cell.
  std::vector<std::uint64_t> cell_key;
  std::vector<std::uint32_t> cell_start;
  for (std::size_t k = 0; k < entries.size(); ++k) {
    if (k == 0 || entries[k].key != entries[k - 1].key) {
      cell_key.push_back(entries[k].key);
      cell_start.push_back(static_cast<std::uint32_t>(k));
    }
  }
  cell_start.push_back(static_cast<std::uint32_t>(entries.size()));
  std::size_t capacity = 16;
  while (capacity < 2 * cell_key.size()) capacity *= 2;
  const std::size_t mask = capacity - 1;
  auto hash = [](std::uint64_t k) {  // splitmix64 finaliser
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ULL;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebULL;
    return k ^ (k >> 31);
  };
  std::vector<std::int32_t> table(capacity, -1);
  for (std::size_t c = 0; c < cell_key.size(); ++c) {
    std::size_t h = hash(cell_key[c]) & mask;
    while (table[h] >= 0) h = (h + 1) & mask;
    table[h] = static_cast<std::int32_t>(c);
  }
  auto find_cell = [&](std::uint64_t key) -> std::int32_t {
    for (std::size_t h = hash(key) & mask;; h = (h + 1) & mask) {
      const std::int32_t c = table[h];
      if (c < 0 || cell_key[c] == key) return c;
    }
  };

  // Tests s against t once the pair is known to meet in cell (cx, cy) of level l: only there
  // if that cell holds the lower corner of the boxes' overlap (so each pair is tested once).
  auto test_pair = [&](const UvTri& s, const UvTri& t, int l, std::uint64_t cx, std::uint64_t cy) {
    if (skip(s, t)) return;
    // Bounding boxes must overlap with positive extent (touching boxes cannot).
    const double ix0 = std::max(s.lo[0], t.lo[0]), ix1 = std::min(s.hi[0], t.hi[0]);
    const double iy0 = std::max(s.lo[1], t.lo[1]), iy1 = std::min(s.hi[1], t.hi[1]);
    if (!(ix0 < ix1 && iy0 < iy1)) return;
    if (cell_of(ix0, lo[0], l) != cx || cell_of(iy0, lo[1], l) != cy) return;
    hit(s, t);
  };
  // Same level: all pairs within each cell.
  for (std::size_t c = 0; c < cell_key.size(); ++c) {
    const std::uint64_t key = cell_key[c];
    const int l = static_cast<int>(key >> 58);
    const std::uint64_t cx = (key >> 29) & ((std::uint64_t{1} << 29) - 1);
    const std::uint64_t cy = key & ((std::uint64_t{1} << 29) - 1);
    for (std::uint32_t a = cell_start[c]; a < cell_start[c + 1]; ++a)
      for (std::uint32_t b = a + 1; b < cell_start[c + 1]; ++b)
        test_pair(ts[entries[a].tri], ts[entries[b].tri], l, cx, cy);
  }
  // Across levels: each triangle looks up the cells its box meets on every coarser level.
  for (std::size_t i = 0; i < n; ++i) {
    const UvTri& s = ts[i];
    for (int l = level[i] + 1; l < kMaxLevels; ++l) {
      if (!((occupied >> l) & 1)) continue;
      const std::uint64_t x0 = cell_of(s.lo[0], lo[0], l), x1 = cell_of(s.hi[0], lo[0], l);
      const std::uint64_t y0 = cell_of(s.lo[1], lo[1], l), y1 = cell_of(s.hi[1], lo[1], l);
      for (std::uint64_t cy = y0; cy <= y1; ++cy) {
        for (std::uint64_t cx = x0; cx <= x1; ++cx) {
          const std::int32_t c = find_cell(pack(l, cx, cy));
          if (c < 0) continue;
          for (std::uint32_t k = cell_start[c]; k < cell_start[c + 1]; ++k)
            test_pair(s, ts[entries[k].tri], l, cx, cy);
        }
      }
    }
  }
}

// The triangles of `tris` with an interior, counter-clockwise, with their boxes.
std::vector<UvTri> uv_triangles(const std::vector<OverlapTriangle>& tris,
                                const std::vector<Vec2d>& uv, bool exact) {
  std::vector<UvTri> ts;
  ts.reserve(tris.size());
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const OverlapTriangle& t = tris[i];
    UvTri u;
    for (int k = 0; k < 3; ++k) u.p[k] = uv[t.v[k]];
    if (!finite2(u.p[0]) || !finite2(u.p[1]) || !finite2(u.p[2])) continue;
    const double a2 = signed_area2(u.p[0], u.p[1], u.p[2]);
    u.size = std::max(
        {norm2(sub2(u.p[1], u.p[0])), norm2(sub2(u.p[2], u.p[1])), norm2(sub2(u.p[0], u.p[2]))});
    const int sign = exact ? orient2d_sign(u.p[0], u.p[1], u.p[2]) : (a2 > 0) - (a2 < 0);
    if (sign == 0 || (!exact && !(std::fabs(a2) > kDegenerateUv * u.size * u.size)))
      continue;  // no interior
    if (sign < 0) std::swap(u.p[1], u.p[2]);
    for (int d = 0; d < 2; ++d) {
      u.lo[d] = std::min({u.p[0][d], u.p[1][d], u.p[2][d]});
      u.hi[d] = std::max({u.p[0][d], u.p[1][d], u.p[2][d]});
    }
    u.face = t.face;
    u.twin = t.twin;
    u.index = static_cast<int>(i);
    ts.push_back(u);
  }
  return ts;
}

// Whether a line a->b (the triangle on its left) keeps every point of q that is not a or b
// itself at least `margin` to its right.
bool separates_by(const Vec2d& a, const Vec2d& b, const Vec2d* q, double margin) {
  const Vec2d ab = sub2(b, a);
  const double need = margin * norm2(ab);
  for (int i = 0; i < 3; ++i) {
    if (q[i] == a || q[i] == b) continue;
    if (orient2d_sign(a, b, q[i]) >= 0 || cross2(ab, sub2(q[i], a)) > -need) return false;
  }
  return true;
}

}  // namespace

std::vector<char> overlapping_faces(std::size_t num_faces, const std::vector<OverlapTriangle>& tris,
                                    const std::vector<Vec2d>& uv, double uv_rounding, bool exact) {
  std::vector<char> overlapping(num_faces, 0);
  for_each_close_pair(
      uv_triangles(tris, uv, exact), 0,
      [&](const UvTri& s, const UvTri& t) {
        return s.face == t.face || (s.twin >= 0 && s.twin == t.twin) ||
               (overlapping[s.face] && overlapping[t.face]);
      },
      [&](const UvTri& s, const UvTri& t) {
        if (exact ? interiors_overlap_exactly(s, t) : interiors_overlap(s, t, uv_rounding)) {
          overlapping[s.face] = 1;
          overlapping[t.face] = 1;
        }
      });
  return overlapping;
}

std::vector<std::pair<int, int>> close_pairs(const std::vector<OverlapTriangle>& tris,
                                             const std::vector<Vec2d>& uv, double margin) {
  std::vector<std::pair<int, int>> out;
  for_each_close_pair(
      uv_triangles(tris, uv, true), margin,
      [&](const UvTri& s, const UvTri& t) {
        return s.face == t.face || (s.twin >= 0 && s.twin == t.twin);
      },
      [&](const UvTri& s, const UvTri& t) {
        for (int i = 0; i < 3; ++i) {
          if (separates_by(s.p[i], s.p[(i + 1) % 3], t.p, margin)) return;
          if (separates_by(t.p[i], t.p[(i + 1) % 3], s.p, margin)) return;
        }
        out.push_back({s.index, t.index});
      });
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace unfold::internal
