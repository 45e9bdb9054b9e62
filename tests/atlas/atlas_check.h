// Independent checks of an atlas layout, shared by the atlas tests: a texel rasteriser (texel
// centres strictly inside each UV triangle) for overlaps and gutters, signed areas for flips, and
// an Euler-characteristic / boundary-loop count for the disc topology of every chart. None of it
// calls the library's metrics or validation.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <string>
#include <vector>

namespace unfold::atlas_test {

using UV = std::array<double, 2>;

struct Tri {
  std::array<int, 3> uv;  // indices into the UV array
  int chart = 0;
};

struct LayoutReport {
  int outside = 0;        // UVs outside [0,1]^2 (or not finite)
  int flipped = 0;        // triangles with non-positive UV signed area
  int overlap_texels = 0; // texel centres inside two triangles
  int gutter_texels = 0;  // texels within `padding` texels of a texel of another chart
  std::string first_problem;
};

inline double signed_area(const UV& a, const UV& b, const UV& c) {
  return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

// `rounding`: the coordinate error of the stored UVs (0 for doubles; 2^-24 for 32-bit floats in
// [0,1]): a triangle whose signed area lies within rounding * perimeter of zero is a needle the
// storage cannot orient, neither flipped nor rasterised.
inline LayoutReport check_layout(const std::vector<UV>& uv, const std::vector<Tri>& tris, int resolution,
                                 int padding, double rounding = 0) {
  const double flip_sign = 1;
  LayoutReport r;
  for (const UV& p : uv)
    if (!(p[0] >= 0 && p[0] <= 1 && p[1] >= 0 && p[1] <= 1)) ++r.outside;
  const int n = resolution;
  std::vector<int> owner(static_cast<std::size_t>(n) * n, -1);  // triangle covering each texel centre
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const UV& a = uv[tris[t].uv[0]];
    const UV& b = uv[tris[t].uv[1]];
    const UV& c = uv[tris[t].uv[2]];
    const double area = flip_sign * signed_area(a, b, c);
    const double perimeter = std::hypot(b[0] - a[0], b[1] - a[1]) + std::hypot(c[0] - b[0], c[1] - b[1]) +
                             std::hypot(a[0] - c[0], a[1] - c[1]);
    if (rounding > 0 && std::abs(area) <= rounding * perimeter) continue;
    if (!(area > 0)) {
      ++r.flipped;
      if (r.first_problem.empty()) r.first_problem = "flipped triangle " + std::to_string(t);
      continue;
    }
    const double x0 = std::min({a[0], b[0], c[0]}) * n, x1 = std::max({a[0], b[0], c[0]}) * n;
    const double y0 = std::min({a[1], b[1], c[1]}) * n, y1 = std::max({a[1], b[1], c[1]}) * n;
    for (int y = std::max(0, static_cast<int>(std::floor(y0 - 0.5))); y <= std::min(n - 1, static_cast<int>(std::ceil(y1))); ++y) {
      for (int x = std::max(0, static_cast<int>(std::floor(x0 - 0.5))); x <= std::min(n - 1, static_cast<int>(std::ceil(x1))); ++x) {
        const UV p{(x + 0.5) / n, (y + 0.5) / n};
        const double w0 = flip_sign * signed_area(b, c, p), w1 = flip_sign * signed_area(c, a, p),
                     w2 = flip_sign * signed_area(a, b, p);
        if (!(w0 > 0 && w1 > 0 && w2 > 0)) continue;  // strictly inside: shared edges never count twice
        int& o = owner[static_cast<std::size_t>(y) * n + x];
        if (o >= 0) {
          ++r.overlap_texels;
          if (r.first_problem.empty())
            r.first_problem = "triangles " + std::to_string(o) + " and " + std::to_string(t) + " overlap at texel (" +
                              std::to_string(x) + ", " + std::to_string(y) + ")";
        } else {
          o = static_cast<int>(t);
        }
      }
    }
  }
  // Gutter: no texel of one chart within `padding` texels (Chebyshev) of another chart's.
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const int o = owner[static_cast<std::size_t>(y) * n + x];
      if (o < 0) continue;
      // Only texels on the edge of their chart's coverage: the texel of a chart nearest to
      // another chart is one of them.
      bool edge = false;
      for (int dy = -1; dy <= 1 && !edge; ++dy)
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= n || yy >= n) continue;
          const int q = owner[static_cast<std::size_t>(yy) * n + xx];
          edge = q < 0 || tris[q].chart != tris[o].chart;
        }
      if (!edge) continue;
      bool near = false;
      for (int dy = -padding; dy <= padding && !near; ++dy)
        for (int dx = -padding; dx <= padding && !near; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= n || yy >= n) continue;
          const int q = owner[static_cast<std::size_t>(yy) * n + xx];
          near = q >= 0 && tris[q].chart != tris[o].chart;
        }
      if (near) {
        ++r.gutter_texels;
        if (r.first_problem.empty())
          r.first_problem = "chart " + std::to_string(tris[o].chart) + " within the gutter of another at texel (" +
                            std::to_string(x) + ", " + std::to_string(y) + ")";
      }
    }
  }
  return r;
}

// Per chart: true when its triangles (UV indices = the vertices of the mesh split along the
// seams) form a topological disc: connected, Euler characteristic 1, one boundary loop, every
// edge on at most two triangles.
inline std::map<int, std::string> non_disc_charts(const std::vector<Tri>& tris) {
  std::map<int, std::vector<int>> by_chart;
  for (std::size_t t = 0; t < tris.size(); ++t) by_chart[tris[t].chart].push_back(static_cast<int>(t));
  std::map<int, std::string> bad;
  for (const auto& [chart, list] : by_chart) {
    std::map<std::pair<int, int>, int> edges;
    std::map<int, int> vertex_id;
    for (int t : list)
      for (int k = 0; k < 3; ++k) {
        int a = tris[t].uv[k], b = tris[t].uv[(k + 1) % 3];
        vertex_id.emplace(a, static_cast<int>(vertex_id.size()));
        if (a > b) std::swap(a, b);
        ++edges[{a, b}];
      }
    std::vector<int> parent(vertex_id.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    std::vector<int> bparent(vertex_id.size());
    std::iota(bparent.begin(), bparent.end(), 0);
    auto broot = [&](int x) {
      while (bparent[x] != x) x = bparent[x] = bparent[bparent[x]];
      return x;
    };
    int boundary_edges = 0, over = 0;
    std::map<int, int> boundary_degree;
    for (const auto& [e, count] : edges) {
      const int a = vertex_id[e.first], b = vertex_id[e.second];
      parent[root(a)] = root(b);
      if (count > 2) ++over;
      if (count == 1) {
        ++boundary_edges;
        bparent[broot(a)] = broot(b);
        ++boundary_degree[a];
        ++boundary_degree[b];
      }
    }
    int components = 0;
    for (std::size_t v = 0; v < parent.size(); ++v) components += root(static_cast<int>(v)) == static_cast<int>(v);
    int loops = 0;
    bool simple = true;
    for (const auto& [v, d] : boundary_degree) {
      loops += broot(v) == v;
      simple = simple && d == 2;
    }
    const long chi = static_cast<long>(vertex_id.size()) - static_cast<long>(edges.size()) + static_cast<long>(list.size());
    if (components != 1 || chi != 1 || loops != 1 || !simple || over > 0)
      bad[chart] = std::to_string(components) + " components, chi " + std::to_string(chi) + ", " +
                   std::to_string(loops) + " boundary loops" + (simple ? "" : ", pinched boundary") +
                   (over ? ", non-manifold edges" : "");
  }
  return bad;
}

// True when the triangles of `chart` lie on one plane (every vertex within 1e-5 of the chart's
// bounding-box diagonal from the plane through three of them) and their UVs are a similarity of
// that plane (every edge's UV length / 3D length within 1e-4 of the mean ratio): a planar chart
// laid out by projection. Such a chart may be an annulus or have several holes (a plate with
// bolt holes: its cuts put both sides on the same UVs) and still map injectively, which
// check_layout's rasteriser verifies.
using P3 = std::array<double, 3>;
inline bool planar_isometry(const std::vector<UV>& uv, const std::vector<P3>& pos, const std::vector<Tri>& tris,
                            int chart) {
  std::vector<int> ts;
  for (std::size_t t = 0; t < tris.size(); ++t)
    if (tris[t].chart == chart) ts.push_back(static_cast<int>(t));
  if (ts.empty()) return false;
  auto sub = [](const P3& a, const P3& b) { return P3{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
  auto cross = [](const P3& a, const P3& b) {
    return P3{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  auto dot = [](const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  // The plane: the largest triangle's.
  P3 n{0, 0, 0}, o{0, 0, 0}, lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  double best = -1;
  for (int t : ts) {
    const P3 &a = pos[tris[t].uv[0]], &b = pos[tris[t].uv[1]], &c = pos[tris[t].uv[2]];
    const P3 x = cross(sub(b, a), sub(c, a));
    if (dot(x, x) > best) best = dot(x, x), n = x, o = a;
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], pos[tris[t].uv[k]][d]);
        hi[d] = std::max(hi[d], pos[tris[t].uv[k]][d]);
      }
  }
  if (!(best > 0)) return false;
  const double len = std::sqrt(best);
  n = {n[0] / len, n[1] / len, n[2] / len};
  const P3 diag = sub(hi, lo);
  const double size = std::sqrt(dot(diag, diag));
  const double tol = 1e-5 * size;
  std::vector<std::array<double, 2>> lengths;  // (3D, UV) per edge
  double l3_sum = 0, l2_sum = 0;
  for (int t : ts)
    for (int k = 0; k < 3; ++k) {
      const int a = tris[t].uv[k], b = tris[t].uv[(k + 1) % 3];
      if (std::abs(dot(sub(pos[a], o), n)) > tol) return false;
      const P3 e = sub(pos[b], pos[a]);
      lengths.push_back({std::sqrt(dot(e, e)), std::hypot(uv[b][0] - uv[a][0], uv[b][1] - uv[a][1])});
      l3_sum += lengths.back()[0];
      l2_sum += lengths.back()[1];
    }
  if (!(l3_sum > 0)) return false;
  // UV length = scale x 3D length, up to 1e-4 of the chart's UV size plus float32 rounding.
  const double scale = l2_sum / l3_sum, slack = 1e-4 * scale * size + std::ldexp(1.0, -22);
  for (const auto& l : lengths)
    if (std::abs(l[1] - scale * l[0]) > slack) return false;
  return true;
}

}  // namespace unfold::atlas_test
