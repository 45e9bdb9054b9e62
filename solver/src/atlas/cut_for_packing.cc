// Straight cuts of irregular charts for packing (cut_for_packing.h). A search, not an optimum:
// lines at `directions` angles and `positions` area quantiles each, the faces split by the side
// their UV centroid lies on, the pieces scored by their minimum-area rectangles (pack.cc's
// chart_axis: rotating calipers on the convex hull), as the packer will place them.
#include "atlas/cut_for_packing.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_set>
#include <utility>

#include "atlas/pack.h"

namespace unfold::internal {

namespace {

// The chart's faces in its local mesh: corners per face, UV centroids and areas, and the faces
// across each local edge (faces glued in the layout).
struct LocalFaces {
  std::vector<int> corner_begin;             // per face, into c.corners (size faces + 1)
  std::vector<Vec2d> centroid;               // UV centroid per face
  std::vector<double> area;                  // UV area per face (> 0 for the layout's orientation)
  std::vector<std::vector<int>> neighbours;  // faces sharing a local edge
  double total_area = 0;
};

std::int64_t edge_key(int a, int b, std::size_t n) {
  return static_cast<std::int64_t>(std::min(a, b)) * static_cast<std::int64_t>(n) + std::max(a, b);
}

LocalFaces local_faces(const RepairedMesh& r, const ChartLayout& c) {
  LocalFaces lf;
  const std::size_t nf = c.faces.size();
  lf.corner_begin.assign(nf + 1, 0);
  for (std::size_t i = 0; i < nf; ++i)
    lf.corner_begin[i + 1] = lf.corner_begin[i] + r.mesh.face_size(c.faces[i]);
  lf.centroid.resize(nf);
  lf.area.resize(nf);
  lf.neighbours.resize(nf);
  std::vector<std::pair<std::int64_t, int>> edges;
  for (std::size_t i = 0; i < nf; ++i) {
    const int b = lf.corner_begin[i], n = lf.corner_begin[i + 1] - b;
    Vec2d m{0, 0};
    double a = 0;
    for (int k = 0; k < n; ++k) {
      const int u = c.corners[b + k], v = c.corners[b + (k + 1) % n];
      m[0] += c.uv[u][0] / n, m[1] += c.uv[u][1] / n;
      a += 0.5 * (c.uv[u][0] * c.uv[v][1] - c.uv[v][0] * c.uv[u][1]);
      edges.push_back({edge_key(u, v, c.vertices.size()), static_cast<int>(i)});
    }
    lf.centroid[i] = m;
    lf.area[i] = std::abs(a);
    lf.total_area += lf.area[i];
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t k = 0; k < edges.size();) {
    std::size_t e = k;
    while (e < edges.size() && edges[e].first == edges[k].first) ++e;
    for (std::size_t i = k; i < e; ++i)
      for (std::size_t j = k; j < e; ++j)
        if (edges[i].second != edges[j].second)
          lf.neighbours[edges[i].second].push_back(edges[j].second);
    k = e;
  }
  return lf;
}

double rect_area_of(const ChartLayout& c, const LocalFaces& lf, const std::vector<int>& faces,
                    std::vector<char>* seen_out, std::vector<Vec2d>* points_out) {
  std::vector<char>& seen = *seen_out;
  std::vector<Vec2d>& points = *points_out;
  points.clear();
  for (int i : faces)
    for (int k = lf.corner_begin[i]; k < lf.corner_begin[i + 1]; ++k)
      if (!seen[c.corners[k]]) seen[c.corners[k]] = 1, points.push_back(c.uv[c.corners[k]]);
  for (int i : faces)
    for (int k = lf.corner_begin[i]; k < lf.corner_begin[i + 1]; ++k) seen[c.corners[k]] = 0;
  const ChartAxis ax = chart_axis(points);
  return ax.length * ax.width;
}

// V - E + F of the faces in the chart's local mesh: 1 for a disc (the pieces are edge-connected
// parts of an embedded layout: fewer means holes).
long euler_characteristic(const ChartLayout& c, const LocalFaces& lf,
                          const std::vector<int>& faces) {
  std::vector<std::int64_t> edges;
  std::vector<int> vertices;
  for (int i : faces) {
    const int b = lf.corner_begin[i], n = lf.corner_begin[i + 1] - b;
    for (int k = 0; k < n; ++k) {
      vertices.push_back(c.corners[b + k]);
      edges.push_back(edge_key(c.corners[b + k], c.corners[b + (k + 1) % n], c.vertices.size()));
    }
  }
  std::sort(edges.begin(), edges.end());
  std::sort(vertices.begin(), vertices.end());
  const long e = std::unique(edges.begin(), edges.end()) - edges.begin();
  const long v = std::unique(vertices.begin(), vertices.end()) - vertices.begin();
  return v - e + static_cast<long>(faces.size());
}

}  // namespace

double rectangularity(const RepairedMesh& r, const ChartLayout& c) {
  const LocalFaces lf = local_faces(r, c);
  const ChartAxis ax = chart_axis(c.uv);
  const double rect = ax.length * ax.width;
  return rect > 0 ? lf.total_area / rect : 1;
}

RectangularCut best_rectangular_cut(const RepairedMesh& r, const ChartLayout& c,
                                    const RectangularCutOptions& options) {
  RectangularCut best;
  const std::size_t nf = c.faces.size();
  if (c.planar || nf < static_cast<std::size_t>(std::max(2, options.min_faces))) return best;
  const LocalFaces lf = local_faces(r, c);
  const ChartAxis whole = chart_axis(c.uv);
  best.chart_rect_area = whole.length * whole.width;
  if (!(best.chart_rect_area > 0) || !(lf.total_area > 0) ||
      lf.total_area >= options.max_rectangularity * best.chart_rect_area ||
      best.chart_rect_area - lf.total_area < options.min_saving)
    return best;
  best.rect_area = std::min(options.max_rect_fraction * best.chart_rect_area,
                            best.chart_rect_area - options.min_saving);
  std::vector<int> order(nf), side(nf), component(nf), stack;
  std::vector<double> proj(nf);
  std::vector<char> seen(c.vertices.size(), 0);
  std::vector<Vec2d> points;
  std::vector<std::vector<int>> pieces;
  for (int d = 0; d < options.directions; ++d) {
    const double theta = M_PI * d / options.directions;
    const Vec2d dir{std::cos(theta), std::sin(theta)};
    for (std::size_t i = 0; i < nf; ++i)
      proj[i] = lf.centroid[i][0] * dir[0] + lf.centroid[i][1] * dir[1];
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return proj[a] < proj[b]; });
    std::size_t at = 0;
    double below = 0;
    for (int q = 1; q <= options.positions; ++q) {
      const double target = lf.total_area * q / (options.positions + 1);
      const std::size_t at_before = at;
      while (at < nf && below + lf.area[order[at]] <= target) below += lf.area[order[at++]];
      if (at == 0 || at == nf || (q > 1 && at == at_before)) continue;
      for (std::size_t k = 0; k < nf; ++k) side[order[k]] = k < at ? 0 : 1;
      // Edge-connected pieces on either side.
      std::fill(component.begin(), component.end(), -1);
      pieces.clear();
      bool ok = true;
      for (std::size_t s = 0; s < nf && ok; ++s) {
        if (component[s] >= 0) continue;
        const int id = static_cast<int>(pieces.size());
        if (id >= options.max_pieces) {
          ok = false;
          break;
        }
        pieces.emplace_back();
        component[s] = id;
        stack.assign(1, static_cast<int>(s));
        while (!stack.empty()) {
          const int f = stack.back();
          stack.pop_back();
          pieces[id].push_back(f);
          for (int g : lf.neighbours[f])
            if (component[g] < 0 && side[g] == side[f]) component[g] = id, stack.push_back(g);
        }
      }
      if (!ok || pieces.size() < 2) continue;
      double sum = 0;
      for (auto& p : pieces) {
        double a = 0;
        for (int f : p) a += lf.area[f];
        if (a < options.min_piece_fraction * lf.total_area) ok = false;
      }
      if (!ok) continue;
      for (const auto& p : pieces) {
        sum += rect_area_of(c, lf, p, &seen, &points);
        if (sum >= best.rect_area) break;
      }
      if (sum >= best.rect_area) continue;
      for (const auto& p : pieces)
        if (euler_characteristic(c, lf, p) != 1) ok = false;
      if (!ok) continue;
      best.rect_area = sum;
      best.pieces = pieces;
    }
  }
  for (auto& p : best.pieces) std::sort(p.begin(), p.end());
  return best;
}

std::vector<ChartLayout> cut_layouts(const RepairedMesh& r, const std::vector<double>& face_area,
                                     const ChartLayout& c, const RectangularCut& cut) {
  std::vector<ChartLayout> out;
  std::unordered_set<int> faces;
  for (std::size_t p = 0; p < cut.pieces.size(); ++p) {
    ChartLayout piece = sub_layout(r, face_area, c, cut.pieces[p], p == 0);
    // At its own 3D scale, as every chart is laid out (flatten_chart.cc): the parts of a chart
    // that distorts areas have other densities than the whole (the torus' inner and outer
    // halves: a texel-density spread of 1.28 at the chart's scale).
    double uv_area = 0;
    const int* corner = piece.corners.data();
    for (int f : piece.faces) {
      const int n = r.mesh.face_size(f);
      for (int k = 1; k + 1 < n; ++k) {
        const Vec2d &a = piece.uv[corner[0]], &b = piece.uv[corner[k]],
                    &d = piece.uv[corner[k + 1]];
        uv_area += 0.5 * std::abs((b[0] - a[0]) * (d[1] - a[1]) - (d[0] - a[0]) * (b[1] - a[1]));
      }
      corner += n;
    }
    if (uv_area > 0 && piece.area_3d > 0) {
      const double scale = std::sqrt(piece.area_3d / uv_area);
      for (Vec2d& q : piece.uv) q = {q[0] * scale, q[1] * scale};
    }
    faces.clear();
    faces.insert(piece.faces.begin(), piece.faces.end());
    for (int cc : c.cuts)
      if (faces.count(r.corner_face[cc])) piece.cuts.push_back(cc);
    out.push_back(std::move(piece));
  }
  return out;
}

}  // namespace unfold::internal
