// round_to_stored_grid (unfold/layout_defects.h): rounding, then the nudges for slivers, then
// the clearance of corners from other faces' triangles.
#include "unfold/layout_defects.h"

#include <algorithm>
#include <cmath>

#include "metrics/orient2d.h"
#include "metrics/uv_overlaps.h"

namespace unfold {
namespace {

using internal::close_pairs;
using internal::orient2d_sign;
using internal::OverlapTriangle;

// The spacing of the grid.
constexpr double kStoredGrid = 0x1p-24;
// The least distance kept between a corner and another face's UV triangle (see the header).
constexpr double kClearance = 0x1p-20;

double to_grid(double x) { return std::clamp(std::nearbyint(x / kStoredGrid) * kStoredGrid, 0.0, 1.0); }

// Whether every fan triangle of face f runs counter-clockwise (exactly) in `uv`.
bool face_positive(const PolygonMesh& mesh, std::size_t f, const std::vector<Vec2d>& uv) {
  const int* v = mesh.face_begin(f);
  for (int k = 1; k + 1 < mesh.face_size(f); ++k)
    if (orient2d_sign(uv[v[0]], uv[v[k]], uv[v[k + 1]]) <= 0) return false;
  return true;
}

// The point of triangle t's boundary nearest to q, and the unit direction from it away from t
// (outward when q is inside or on the boundary). false for a degenerate triangle.
bool away_from(const Vec2d* t, const Vec2d& q, Vec2d* from, Vec2d* dir) {
  double best = HUGE_VAL;
  const bool inside = orient2d_sign(t[0], t[1], q) >= 0 && orient2d_sign(t[1], t[2], q) >= 0 && orient2d_sign(t[2], t[0], q) >= 0;
  for (int k = 0; k < 3; ++k) {
    const Vec2d& a = t[k];
    const Vec2d& b = t[(k + 1) % 3];
    const Vec2d ab{b[0] - a[0], b[1] - a[1]};
    const double len2 = ab[0] * ab[0] + ab[1] * ab[1];
    if (!(len2 > 0)) continue;
    const double s = std::clamp(((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1]) / len2, 0.0, 1.0);
    const Vec2d c{a[0] + s * ab[0], a[1] + s * ab[1]};
    const double d2 = (q[0] - c[0]) * (q[0] - c[0]) + (q[1] - c[1]) * (q[1] - c[1]);
    if (d2 >= best) continue;
    best = d2;
    *from = c;
    const double len = std::sqrt(len2);
    const Vec2d outward{ab[1] / len, -ab[0] / len};  // right of a->b: outside a CCW triangle
    const double d = std::sqrt(d2);
    *dir = inside || !(d > 0) ? outward : Vec2d{(q[0] - c[0]) / d, (q[1] - c[1]) / d};
  }
  return best < HUGE_VAL;
}

}  // namespace

int round_to_stored_grid(const PolygonMesh& split, std::vector<Vec2d>* uv_out) {
  std::vector<Vec2d>& uv = *uv_out;
  const std::vector<Vec2d> laid = uv;
  for (Vec2d& p : uv) p = {to_grid(p[0]), to_grid(p[1])};
  // Faces around each UV (CSR).
  std::vector<int> start(uv.size() + 1, 0), around;
  for (int v : split.face_indices) ++start[v + 1];
  for (std::size_t i = 0; i < uv.size(); ++i) start[i + 1] += start[i];
  around.resize(start.back());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (std::size_t f = 0; f < split.num_faces(); ++f)
    for (const int* v = split.face_begin(f); v != split.face_begin(f) + split.face_size(f); ++v) around[fill[*v]++] = static_cast<int>(f);
  auto star_positive = [&](int v) {
    for (int k = start[v]; k < start[v + 1]; ++k)
      if (!face_positive(split, around[k], uv)) return false;
    return true;
  };
  int fixes = 0;
  for (std::size_t f = 0; f < split.num_faces(); ++f) {
    if (face_positive(split, f, uv) || !face_positive(split, f, laid)) continue;  // fine, or flipped before
    // A corner moved by up to two grid steps (nearest first) keeping every face around it positive.
    bool fixed = false;
    for (int r = 1; r <= 2 && !fixed; ++r)
      for (const int* v = split.face_begin(f); v != split.face_begin(f) + split.face_size(f) && !fixed; ++v) {
        const Vec2d at = uv[*v];
        for (int dy = -r; dy <= r && !fixed; ++dy)
          for (int dx = -r; dx <= r && !fixed; ++dx) {
            if (std::max(std::abs(dx), std::abs(dy)) != r) continue;
            uv[*v] = {std::clamp(at[0] + dx * kStoredGrid, 0.0, 1.0), std::clamp(at[1] + dy * kStoredGrid, 0.0, 1.0)};
            fixed = star_positive(*v);
          }
        if (!fixed) uv[*v] = at;
      }
    fixes += fixed;
  }

  // Clearance: a corner that comes within kClearance of another face's triangle (a T-junction
  // of the input, the two sides of a cut laid out touching) moves away from it, so that the
  // stored grid, or a coarser one (Draco's), cannot round it inside.
  std::vector<OverlapTriangle> tris;
  for (std::size_t f = 0; f < split.num_faces(); ++f) {
    const int* v = split.face_begin(f);
    for (int k = 1; k + 1 < split.face_size(f); ++k) tris.push_back({{v[0], v[k], v[k + 1]}, static_cast<int>(f)});
  }
  // Up to 4 rounds, while a round moves a corner: a round that moves none would find the same
  // pairs again (pairs with no corner to move: their corners keep the clearance, the edges come
  // close elsewhere; the 1M-face torus atlas of bench/large_meshes.sh has 52,395 of them, and
  // each of its rounds took 0.75 s).
  for (int round = 0; round < 4; ++round) {
    const std::vector<std::pair<int, int>> close = close_pairs(tris, uv, kClearance);
    if (close.empty()) break;
    const int fixes_before = fixes;
    for (const auto& [i, j] : close)
      for (const auto& [mover, other] : {std::pair<int, int>{i, j}, std::pair<int, int>{j, i}}) {
        Vec2d t[3];
        for (int k = 0; k < 3; ++k) t[k] = uv[tris[other].v[k]];
        if (orient2d_sign(t[0], t[1], t[2]) < 0) std::swap(t[1], t[2]);
        for (int v : tris[mover].v) {
          const Vec2d at = uv[v];
          if (at == t[0] || at == t[1] || at == t[2]) continue;  // a shared corner
          Vec2d from, dir;
          if (!away_from(t, at, &from, &dir)) continue;
          const double gap = std::hypot(at[0] - from[0], at[1] - from[1]);
          const bool inside = orient2d_sign(t[0], t[1], at) >= 0 && orient2d_sign(t[1], t[2], at) >= 0 &&
                              orient2d_sign(t[2], t[0], at) >= 0;
          if (!inside && gap >= kClearance) continue;
          uv[v] = {to_grid(from[0] + 2 * kClearance * dir[0]), to_grid(from[1] + 2 * kClearance * dir[1])};
          if (star_positive(v)) {
            ++fixes;
          } else {
            uv[v] = at;
          }
        }
      }
    if (fixes == fixes_before) break;
  }
  return fixes;
}

}  // namespace unfold
