// measure_layout_defects (layout_defects.h). Three passes over the file's triangles:
//   1. surface pieces and their winding: triangles joined across edges (3D edges with exactly
//      two sides, or shared UV edges), a breadth-first walk giving each triangle +1 or -1 by
//      whether it runs the way of its piece's first triangle; the minority of each piece is
//      wound inconsistently;
//   2. UV islands (union-find over shared UV edges) and each triangle's exact UV orientation
//      times its winding sign: against its island's majority, or zero, it is flipped;
//   3. overlaps: the exact narrow phase of uv_overlaps.cc.
// Positions and UVs are compared exactly: the file's vertices are split wherever either differs.
#include "unfold/layout_defects.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <numeric>
#include <tuple>

#include "metrics/orient2d.h"
#include "metrics/uv_overlaps.h"

namespace unfold {
namespace {

// As in metrics.cc: a 3D triangle is degenerate below this relative area.
constexpr double kDegenerate3d = 1e-12;

struct Tri {
  int v[3];
  int face;
};

// Ids equal exactly when the keys are equal (ids in first-seen order of the sorted keys).
template <class Key>
std::vector<int> ids_of(const std::vector<Key>& keys) {
  std::vector<int> order(keys.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
  std::vector<int> id(keys.size());
  int next = -1;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k == 0 || keys[order[k]] != keys[order[k - 1]]) ++next;
    id[order[k]] = next;
  }
  return id;
}

int find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// One side of a triangle: the edge a -> b (ids) of triangle t.
struct Side {
  int lo, hi;
  bool forward;  // a < b
  int tri;
};

// The triangles' sides sorted by (lo, hi, tri): two stable counting sorts, by hi then by lo,
// of the sides in triangle order (ids are below num_ids; a comparison sort of the 3M sides of a
// 1M-face atlas took 0.3-0.5 s).
std::vector<Side> sides_of(const std::vector<Tri>& tris, const std::vector<int>& id, int num_ids) {
  std::vector<Side> sides;
  sides.reserve(3 * tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = id[tris[t].v[k]], b = id[tris[t].v[(k + 1) % 3]];
      sides.push_back({std::min(a, b), std::max(a, b), a < b, static_cast<int>(t)});
    }
  std::vector<Side> sorted(sides.size());
  std::vector<std::size_t> start(static_cast<std::size_t>(num_ids) + 1);
  for (int pass = 0; pass < 2; ++pass) {
    auto key = [pass](const Side& side) { return static_cast<std::size_t>(pass == 0 ? side.hi : side.lo); };
    std::fill(start.begin(), start.end(), 0);
    for (const Side& side : sides) ++start[key(side) + 1];
    for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
    for (const Side& side : sides) sorted[start[key(side)]++] = side;
    sides.swap(sorted);
  }
  return sides;
}

// Calls f(first, last) for each run of sides on the same edge.
template <class F>
void for_each_edge(const std::vector<Side>& sides, F f) {
  for (std::size_t b = 0, e = 0; b < sides.size(); b = e) {
    e = b + 1;
    while (e < sides.size() && sides[e].lo == sides[b].lo && sides[e].hi == sides[b].hi) ++e;
    f(b, e);
  }
}

// Pass 1's results: the triangles, their twin ids for the overlap test, the UV islands'
// union-find and each triangle's winding against its piece's majority.
struct Winding {
  std::vector<Tri> tris;
  std::vector<int> twin;
  std::vector<int> island;
  std::vector<int> winding;         // +1 / -1
  std::vector<char> inconsistent;   // per face
};

Winding wind(const PolygonMesh& mesh, const std::vector<Vec2d>& uv) {
  Winding result;
  const std::size_t nv = std::min(mesh.num_vertices(), uv.size());
  std::vector<Tri>& tris = result.tris;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int n = mesh.face_size(f);
    const int* idx = mesh.face_begin(f);
    if (n < 3 || std::any_of(idx, idx + n, [&](int i) { return i < 0 || static_cast<std::size_t>(i) >= nv; })) continue;
    for (int i = 1; i + 1 < n; ++i) {
      const Vec3d& p0 = mesh.positions[idx[0]];
      const Vec3d& p1 = mesh.positions[idx[i]];
      const Vec3d& p2 = mesh.positions[idx[i + 1]];
      const double e[3][3] = {{p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]},
                              {p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]},
                              {p0[0] - p2[0], p0[1] - p2[1], p0[2] - p2[2]}};
      double lmax2 = 0;
      for (const auto& d : e) lmax2 = std::max(lmax2, d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double c[3] = {e[0][1] * e[2][2] - e[0][2] * e[2][1], e[0][2] * e[2][0] - e[0][0] * e[2][2],
                           e[0][0] * e[2][1] - e[0][1] * e[2][0]};
      const double a2 = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
      if (!(a2 > kDegenerate3d * lmax2) || !std::isfinite(a2)) continue;
      tris.push_back({{idx[0], idx[i], idx[i + 1]}, static_cast<int>(f)});
    }
  }
  const std::size_t nt = tris.size();

  // Vertex ids by exact position, and by exact (position, UV).
  std::vector<std::array<double, 3>> pos_key(nv);
  for (std::size_t v = 0; v < nv; ++v) pos_key[v] = {mesh.positions[v][0], mesh.positions[v][1], mesh.positions[v][2]};
  const std::vector<int> pos_id = ids_of(pos_key);
  std::vector<std::tuple<int, double, double>> uv_key(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const bool finite = std::isfinite(uv[v][0]) && std::isfinite(uv[v][1]);  // NaN would break the sort
    uv_key[v] = {pos_id[v], finite ? uv[v][0] : HUGE_VAL, finite ? uv[v][1] : HUGE_VAL};
  }
  const std::vector<int> uv_id = ids_of(uv_key);

  // The same triangle written twice (a double-sided copy, same corners).
  std::vector<std::array<int, 3>> corners(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    corners[t] = {uv_id[tris[t].v[0]], uv_id[tris[t].v[1]], uv_id[tris[t].v[2]]};
    std::sort(corners[t].begin(), corners[t].end());
  }
  const std::vector<int> same = ids_of(corners);
  // The same polygon written twice (a quad's copy fans from another corner: other triangles,
  // the same texels): its triangles and the first copy's share one twin id for the overlap test,
  // and its winding is linked to the first copy's as for a triangle.
  std::vector<int>& twin = result.twin;
  twin = same;
  std::vector<std::array<int, 3>> copy_links;  // (first copy's triangle, copy's triangle, parity)
  {
    std::vector<int> first_tri(mesh.num_faces(), -1), tri_count(mesh.num_faces(), 0);
    for (std::size_t t = 0; t < nt; ++t) {
      if (first_tri[tris[t].face] < 0) first_tri[tris[t].face] = static_cast<int>(t);
      ++tri_count[tris[t].face];
    }
    std::vector<std::vector<int>> keys;
    std::vector<int> polygon_faces;
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      if (mesh.face_size(f) <= 3 || first_tri[f] < 0) continue;
      std::vector<int> key;
      for (int c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c)
        key.push_back(uv_id[mesh.face_indices[c]]);
      std::sort(key.begin(), key.end());
      keys.push_back(std::move(key));
      polygon_faces.push_back(static_cast<int>(f));
    }
    const std::vector<int> polygon_id = ids_of(keys);
    std::vector<int> first_face(keys.size(), -1);
    auto corner_id = [&](int f, int k) { return uv_id[mesh.face_begin(f)[k]]; };
    for (std::size_t i = 0; i < polygon_faces.size(); ++i) {
      const int f = polygon_faces[i];
      int& g = first_face[polygon_id[i]];
      if (g < 0) {
        g = f;
        continue;
      }
      const int n = mesh.face_size(f);
      int k = 0;
      while (k < n && corner_id(f, k) != corner_id(g, 0)) ++k;
      if (k == n || mesh.face_size(g) != n) continue;
      const bool same_order = corner_id(f, (k + 1) % n) == corner_id(g, 1);
      if (!same_order && corner_id(f, (k + n - 1) % n) != corner_id(g, 1))
        continue;  // another polygon
      copy_links.push_back({first_tri[g], first_tri[f], same_order ? 0 : 1});
      for (int face : {f, g})
        for (int t = first_tri[face]; t < first_tri[face] + tri_count[face]; ++t)
          twin[t] = static_cast<int>(nt) + polygon_id[i];
    }
  }
  // Pass 1: the winding graph (parity 0: the shared edge runs opposite ways, consistent) and
  // the UV islands. UV links (shared UV edges, double-sided copies) decide the winding within an
  // island before 3D links join islands: a surface that cannot be oriented (a Moebius strip, cut
  // by a seam) then shows its conflict on the seam, not inside an island.
  struct Link {
    int tri, parity;
    bool uv;
  };
  // The links in the order made, then each triangle's in that order (CSR: one vector per
  // triangle cost 0.25 s of allocations on a 1M-face atlas).
  struct LinkMade {
    int a, b, parity;
    bool uv;
  };
  std::vector<LinkMade> links;
  links.reserve(3 * nt);
  auto link = [&](int a, int b, int parity, bool uv_link) { links.push_back({a, b, parity, uv_link}); };
  // Triangles of two faces that are copies of one triangle or polygon.
  auto copies = [&](int a, int b) { return twin[a] == twin[b] && tris[a].face != tris[b].face; };
  auto link_sides = [&](const Side& a, const Side& b, bool uv_link) {
    link(a.tri, b.tri, a.forward == b.forward ? 1 : 0, uv_link);
  };
  std::vector<int>& island = result.island;
  island.resize(nt);
  std::iota(island.begin(), island.end(), 0);
  const int num_uv_ids = uv_id.empty() ? 0 : *std::max_element(uv_id.begin(), uv_id.end()) + 1;
  const std::vector<Side> uv_sides = sides_of(tris, uv_id, num_uv_ids);
  for_each_edge(uv_sides, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b + 1; k < e; ++k)
      island[find(island, uv_sides[k].tri)] = find(island, uv_sides[b].tri);
    if (e - b == 2 && !copies(uv_sides[b].tri, uv_sides[b + 1].tri))
      link_sides(uv_sides[b], uv_sides[b + 1], true);
  });
  const int num_pos_ids = pos_id.empty() ? 0 : *std::max_element(pos_id.begin(), pos_id.end()) + 1;
  const std::vector<Side> pos_sides = sides_of(tris, pos_id, num_pos_ids);
  for_each_edge(pos_sides, [&](std::size_t b, std::size_t e) {
    if (e - b == 2 && pos_sides[b].tri != pos_sides[b + 1].tri &&
        !copies(pos_sides[b].tri, pos_sides[b + 1].tri))
      link_sides(pos_sides[b], pos_sides[b + 1], false);
  });
  // A copy's winding against the original's, so that a back face sharing its front's texels is
  // wound against it, not flipped (their shared sides above are not links: a copy's side runs
  // the way of the original's, whatever their windings).
  {
    std::vector<int> first(nt, -1);
    for (std::size_t t = 0; t < nt; ++t) {
      int& f = first[same[t]];
      if (f < 0) {
        f = static_cast<int>(t);
        continue;
      }
      // Same cyclic order: same winding.
      const int* a = tris[f].v;
      const int* b = tris[t].v;
      int k = 0;
      while (k < 3 && uv_id[b[k]] != uv_id[a[0]]) ++k;
      const bool same_order = k < 3 && uv_id[b[(k + 1) % 3]] == uv_id[a[1]];
      link(f, static_cast<int>(t), same_order ? 0 : 1, true);
    }
  }
  for (const auto& [a, b, parity] : copy_links) link(a, b, parity, true);
  std::vector<std::size_t> adjacent_start(nt + 1, 0);
  for (const LinkMade& l : links) {
    ++adjacent_start[l.a + 1];
    ++adjacent_start[l.b + 1];
  }
  for (std::size_t t = 0; t < nt; ++t) adjacent_start[t + 1] += adjacent_start[t];
  std::vector<Link> adjacent(adjacent_start[nt]);
  {
    std::vector<std::size_t> fill(adjacent_start.begin(), adjacent_start.end() - 1);
    for (const LinkMade& l : links) {
      adjacent[fill[l.a]++] = {l.b, l.parity, l.uv};
      adjacent[fill[l.b]++] = {l.a, l.parity, l.uv};
    }
  }
  links = {};
  // A 0-1 breadth-first walk: UV links at the front of the queue, 3D links at the back; a
  // triangle takes the winding of the first entry popped for it.
  std::vector<int>& winding = result.winding;  // +1 / -1 relative to the piece's first triangle
  winding.assign(nt, 0);
  std::vector<int> piece(nt, -1);
  std::vector<std::array<int, 2>> piece_count;  // triangles of winding +1, -1
  std::deque<std::pair<int, int>> queue;        // (triangle, winding)
  for (std::size_t s = 0; s < nt; ++s) {
    if (piece[s] >= 0) continue;
    const int p = static_cast<int>(piece_count.size());
    piece_count.push_back({0, 0});
    queue.assign(1, {static_cast<int>(s), 1});
    while (!queue.empty()) {
      const auto [t, w] = queue.front();
      queue.pop_front();
      if (piece[t] >= 0) continue;
      piece[t] = p;
      winding[t] = w;
      ++piece_count[p][w > 0 ? 0 : 1];
      for (std::size_t k = adjacent_start[t]; k < adjacent_start[t + 1]; ++k) {
        const Link& l = adjacent[k];
        if (piece[l.tri] >= 0) continue;
        const std::pair<int, int> next{l.tri, l.parity ? -w : w};
        if (l.uv) queue.push_front(next);
        else queue.push_back(next);
      }
    }
  }
  std::vector<char>& inconsistent = result.inconsistent;
  inconsistent.assign(mesh.num_faces(), 0);
  for (std::size_t t = 0; t < nt; ++t) {
    // Each piece's majority is its winding (a tie keeps the first triangle's).
    if (piece_count[piece[t]][1] > piece_count[piece[t]][0]) winding[t] = -winding[t];
    if (winding[t] < 0) inconsistent[tris[t].face] = 1;
  }
  return result;
}

}  // namespace

int count_inconsistent_winding_faces(const PolygonMesh& mesh, const std::vector<Vec2d>& uv) {
  const Winding w = wind(mesh, uv);
  return static_cast<int>(std::count(w.inconsistent.begin(), w.inconsistent.end(), 1));
}

LayoutDefects measure_layout_defects(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                                     std::vector<char>* face_defect) {
  LayoutDefects out;
  out.faces = static_cast<int>(mesh.num_faces());
  Winding w = wind(mesh, uv);
  const std::vector<Tri>& tris = w.tris;
  const std::size_t nt = tris.size();
  std::vector<int>& island = w.island;
  const std::vector<int>& winding = w.winding;
  const std::vector<int>& twin = w.twin;
  const std::vector<char>& inconsistent = w.inconsistent;
  std::vector<char> flipped(mesh.num_faces(), 0);

  // Pass 2: orientation against the island's majority.
  std::vector<int> sigma(nt);
  std::vector<std::array<int, 2>> island_count(nt, {0, 0});  // by island root: +1, -1
  for (std::size_t t = 0; t < nt; ++t) {
    const Vec2d& a = uv[tris[t].v[0]];
    const Vec2d& b = uv[tris[t].v[1]];
    const Vec2d& c = uv[tris[t].v[2]];
    const bool finite = std::isfinite(a[0] + a[1] + b[0] + b[1] + c[0] + c[1]);
    sigma[t] = finite ? internal::orient2d_sign(a, b, c) * winding[t] : 0;
    island[t] = find(island, static_cast<int>(t));
    if (sigma[t] != 0) ++island_count[island[t]][sigma[t] > 0 ? 0 : 1];
  }
  std::vector<char> mirrored(mesh.num_faces(), 0);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& count = island_count[island[t]];
    const int majority = count[1] > count[0] ? -1 : 1;
    if (sigma[t] != majority) flipped[tris[t].face] = 1;
    if (majority < 0) mirrored[tris[t].face] = 1;
    if (island[t] == static_cast<int>(t)) ++out.islands;
  }

  // Pass 3: overlaps; the same triangle or polygon written twice (same corners) is one use of
  // its texels.
  std::vector<internal::OverlapTriangle> ot(nt);
  for (std::size_t t = 0; t < nt; ++t)
    ot[t] = {{tris[t].v[0], tris[t].v[1], tris[t].v[2]}, tris[t].face, twin[t]};
  const std::vector<char> overlapping =
      internal::overlapping_faces(mesh.num_faces(), ot, uv, 0, true);

  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    out.flipped_faces += flipped[f];
    out.overlapping_faces += overlapping[f];
    out.inconsistent_winding_faces += inconsistent[f];
    out.mirrored_island_faces += mirrored[f];
  }
  if (face_defect) {
    face_defect->assign(mesh.num_faces(), 0);
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) (*face_defect)[f] = static_cast<char>(flipped[f] | 2 * overlapping[f]);
  }
  return out;
}

Metrics metrics_as_stored(const PolygonMesh& mesh, const std::vector<Vec2d>& uv, LayoutDefects* defects) {
  Metrics m = compute_metrics(mesh, uv, 0, Overlaps::kSkip);
  const LayoutDefects d = measure_layout_defects(mesh, uv);
  m.flipped_faces = d.flipped_faces;
  m.overlapping_faces = d.overlapping_faces;
  if (defects) *defects = d;
  return m;
}

namespace {

double orient(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

double point_segment_distance(const Vec2d& p, const Vec2d& a, const Vec2d& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1], len2 = dx * dx + dy * dy;
  const double t =
      len2 > 0 ? std::clamp(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

bool inside_triangle(const Vec2d& p, const std::array<Vec2d, 3>& t) {
  const double a = orient(t[0], t[1], p), b = orient(t[1], t[2], p), c = orient(t[2], t[0], p);
  return (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
}

}  // namespace

double uv_triangle_distance(const std::array<Vec2d, 3>& s, const std::array<Vec2d, 3>& t) {
  for (int k = 0; k < 3; ++k)
    if (inside_triangle(s[k], t) || inside_triangle(t[k], s)) return 0;
  double d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec2d &a = s[i], &b = s[(i + 1) % 3], &c = t[j], &e = t[(j + 1) % 3];
      if (orient(a, b, c) * orient(a, b, e) < 0 && orient(c, e, a) * orient(c, e, b) < 0) return 0;
      d = std::min({d, point_segment_distance(a, c, e), point_segment_distance(c, a, b)});
    }
  return d;
}

}  // namespace unfold
