// Flattening one chart of the atlas, see flatten_chart.h.
#include "atlas/flatten_chart.h"

#include <algorithm>
#include <cmath>

#include "structure/tangent_plane.h"

namespace unfold::internal {
namespace {

constexpr double kCopiesMeet = 1e-5;  // ChartLayout::copies_meet, relative to the layout's size


// min over triangles of (UV area / 3D area) / (total UV area / total 3D area); triangles that
// are degenerate in 3D are skipped; a flipped triangle gives a negative value.
double min_area_scale(const PolygonMesh& m, const std::vector<Vec2d>& uv) {
  std::vector<std::pair<double, double>> areas;  // (3D, signed UV)
  double total3 = 0, total_uv = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* v = m.face_begin(f);
    for (int k = 1; k + 1 < m.face_size(f); ++k) {
      const Vec3d& p = m.positions[v[0]];
      const Vec3d& q = m.positions[v[k]];
      const Vec3d& r = m.positions[v[k + 1]];
      const double a[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, b[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
      const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
      const double a3 = 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
      const Vec2d& s = uv[v[0]];
      const Vec2d& t = uv[v[k]];
      const Vec2d& w = uv[v[k + 1]];
      const double auv = 0.5 * ((t[0] - s[0]) * (w[1] - s[1]) - (t[1] - s[1]) * (w[0] - s[0]));
      areas.emplace_back(a3, auv);
      total3 += a3;
      total_uv += std::fabs(auv);
    }
  }
  if (!(total3 > 0) || !(total_uv > 0)) return 0;
  const double mean = total_uv / total3;
  double lo = 1;
  for (const auto& [a3, auv] : areas)
    if (a3 > 1e-12 * total3) lo = std::min(lo, auv / (a3 * mean));
  return lo;
}

double signed_area(const PolygonMesh& m, const std::vector<Vec2d>& uv) {
  double a = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* v = m.face_begin(f);
    for (int k = 1; k + 1 < m.face_size(f); ++k) {
      const Vec2d& p = uv[v[0]];
      const Vec2d& q = uv[v[k]];
      const Vec2d& r = uv[v[k + 1]];
      a += 0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]));
    }
  }
  return a;
}

}  // namespace

StatusOr<ChartLayout> Flattener::flatten(const internal::Chart& chart, const ParameterizeOptions& options) {
  const PolygonMesh& m = r_.mesh;
  const std::vector<int>& faces = chart.faces;
  ChartLayout out;
  out.faces = faces;
  out.cuts = chart.cuts;
  for (int f : faces) in_chart_[f] = 1;
  for (int c : chart.cuts) cut_[c] = 1;
  // Wedges: the chart's corners joined across its glued edges.
  auto root = [&](int c) { return wedges_.of(c); };
  for (int f : faces)
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) wedges_.reset(c);
  for (int f : faces)
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const int o = r_.opposite[c];
      if (o > c && !cut_[c] && in_chart_[r_.corner_face[o]]) wedges_.glue(c);
    }
  PolygonMesh cm;
  std::vector<int> face;
  for (int f : faces) {
    out.area_3d += grower_.face_areas()[f];
    face.clear();
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const int w = root(c);
      if (local_of_[w] < 0) {
        local_of_[w] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(m.face_indices[c]);
        cm.positions.push_back(m.positions[m.face_indices[c]]);
      }
      face.push_back(local_of_[w]);
      out.corners.push_back(local_of_[w]);
    }
    cm.add_face(face);
  }
  for (int f : faces) {
    in_chart_[f] = 0;
    for (int c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) local_of_[root(c)] = -1;
  }
  for (int c : chart.cuts) cut_[c] = 0;
  if (faces.size() == 1) {
    out.planar = true;
    out.uv = planar_layout(cm, grower_.own_face_normals()[faces[0]]);
    out.result.metrics = compute_metrics(cm, out.uv);
    out.result.summary.termination = Termination::kLinearSolve;
    out.judged = out.result.metrics;
    return out;
  }
  // A planar chart: its projection on the plane is isometric, the exact minimum of every
  // energy but the circle term's (H, L', L, A, B all vanish) with a free boundary, and puts
  // both sides of a cut on the same points.
  if (!digital_ && options.boundary == BoundaryMode::kFree && options.weights.circle == 0 &&
      options.pins.empty()) {
    const ChartGrower::Plane plane = grower_.plane(faces);
    if (plane.planar) {
      out.uv = planar_layout(cm, plane.normal);
      out.result.metrics = compute_metrics(cm, out.uv);
      if (out.result.metrics.flipped_faces == 0 && out.result.metrics.overlapping_faces == 0) {
        out.projected = true;
        out.result.summary.termination = Termination::kLinearSolve;
        out.judged = out.result.metrics;
        out.min_area_scale = min_area_scale(cm, out.uv);
        return out;
      }
      out.uv.clear();
    }
  }
  StatusOr<Parameterization> res = parameterize(cm, options, progress_);
  if (!res.ok()) return res.status();
  out.result = std::move(res).value();
  out.uv = out.result.uv;
  out.judged = out.result.metrics;
  if (digital_) {
    PolygonMesh soup;
    std::vector<Vec2d> soup_uv;
    projected_surfels(cm, faces, out.uv, &soup, &soup_uv);
    const Metrics smooth = compute_metrics(soup, soup_uv);
    out.judged.angle_error_mean_rad = smooth.angle_error_mean_rad;
    out.judged.area_ratio_mean = smooth.area_ratio_mean;
    out.min_area_scale = min_area_scale(soup, soup_uv);
  } else {
    out.min_area_scale = min_area_scale(cm, out.uv);
  }
  for (const Vec2d& p : out.uv)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return SolverFailed("non-finite chart layout");
  out.copies_meet = copies_meet(out.vertices, out.uv);
  // Common texel density: every chart at the scale of its 3D area.
  const double a = signed_area(cm, out.uv);
  if (!(a > 0)) return SolverFailed("the chart layout has no positive area");
  const double s = std::sqrt(out.area_3d / a);
  for (Vec2d& p : out.uv) p = {p[0] * s, p[1] * s};
  return out;
}

bool Flattener::copies_meet(const std::vector<int>& vertices, const std::vector<Vec2d>& uv) {
  if (uv.empty()) return false;
  Vec2d lo = uv[0], hi = uv[0];
  for (const Vec2d& p : uv)
    for (int d = 0; d < 2; ++d) lo[d] = std::min(lo[d], p[d]), hi[d] = std::max(hi[d], p[d]);
  const double tol = kCopiesMeet * std::max(hi[0] - lo[0], hi[1] - lo[1]);
  std::vector<std::pair<int, int>> by_vertex(vertices.size());  // (repaired vertex, local)
  for (std::size_t k = 0; k < vertices.size(); ++k) by_vertex[k] = {vertices[k], static_cast<int>(k)};
  std::sort(by_vertex.begin(), by_vertex.end());
  for (std::size_t a = 0; a < by_vertex.size(); ++a)
    for (std::size_t b = a + 1; b < by_vertex.size() && by_vertex[b].first == by_vertex[a].first; ++b) {
      const Vec2d &p = uv[by_vertex[a].second], &q = uv[by_vertex[b].second];
      if (std::hypot(p[0] - q[0], p[1] - q[1]) <= tol) return true;
    }
  return false;
}

std::vector<Vec2d> Flattener::planar_layout(const PolygonMesh& cm, const Vec3d& n) {
  const Vec3d& o = cm.positions[0];
  Vec3d u{cm.positions[1][0] - o[0], cm.positions[1][1] - o[1], cm.positions[1][2] - o[2]};
  const double un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
  u = {u[0] - un * n[0], u[1] - un * n[1], u[2] - un * n[2]};
  const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  u = {u[0] / ul, u[1] / ul, u[2] / ul};
  const Vec3d w{n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
  std::vector<Vec2d> uv(cm.positions.size());
  for (std::size_t v = 0; v < uv.size(); ++v) {
    const Vec3d d{cm.positions[v][0] - o[0], cm.positions[v][1] - o[1], cm.positions[v][2] - o[2]};
    uv[v] = {d[0] * u[0] + d[1] * u[1] + d[2] * u[2], d[0] * w[0] + d[1] * w[1] + d[2] * w[2]};
  }
  return uv;
}

void Flattener::projected_surfels(const PolygonMesh& cm, const std::vector<int>& faces, const std::vector<Vec2d>& uv,
                                  PolygonMesh* soup_out, std::vector<Vec2d>* uv_out) const {
  PolygonMesh& soup = *soup_out;
  std::vector<Vec2d>& soup_uv = *uv_out;
  std::vector<int> face;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const Vec3d n = internal::tangent_plane_normal(grower_.face_normals()[faces[i]],
                                                   grower_.own_face_normals()[faces[i]], min_tangent_cos_);
    const int* v = cm.face_begin(i);
    const int k = cm.face_size(i);
    Vec3d c{0, 0, 0};
    for (int j = 0; j < k; ++j)
      for (int d = 0; d < 3; ++d) c[d] += cm.positions[v[j]][d] / k;
    face.clear();
    for (int j = 0; j < k; ++j) {
      const Vec3d& x = cm.positions[v[j]];
      const double h = (x[0] - c[0]) * n[0] + (x[1] - c[1]) * n[1] + (x[2] - c[2]) * n[2];
      face.push_back(static_cast<int>(soup.positions.size()));
      soup.positions.push_back({x[0] - h * n[0], x[1] - h * n[1], x[2] - h * n[2]});
      soup_uv.push_back(uv[v[j]]);
    }
    soup.add_face(face);
  }
}

// The piece of chart c's layout on its faces c.faces[which[..]]: the same UVs, its metrics
// recomputed. The first piece keeps c's solver summary; the others get none of its iterations,
// energies and times (the atlas sums them over its charts).
ChartLayout sub_layout(const RepairedMesh& r, const std::vector<double>& face_area, const ChartLayout& c,
                       const std::vector<int>& which, bool first) {
  ChartLayout out;
  std::vector<int> local(c.vertices.size(), -1), corner_begin(c.faces.size() + 1, 0);
  for (std::size_t i = 0; i < c.faces.size(); ++i) corner_begin[i + 1] = corner_begin[i] + r.mesh.face_size(c.faces[i]);
  PolygonMesh cm;
  std::vector<int> face;
  for (int i : which) {
    out.faces.push_back(c.faces[i]);
    out.area_3d += face_area[c.faces[i]];
    face.clear();
    for (int k = corner_begin[i]; k < corner_begin[i + 1]; ++k) {
      int& l = local[c.corners[k]];
      if (l < 0) {
        l = static_cast<int>(out.vertices.size());
        out.vertices.push_back(c.vertices[c.corners[k]]);
        out.uv.push_back(c.uv[c.corners[k]]);
        cm.positions.push_back(r.mesh.positions[c.vertices[c.corners[k]]]);
      }
      out.corners.push_back(l);
      face.push_back(l);
    }
    cm.add_face(face);
  }
  out.result.summary = c.result.summary;
  if (!first) {
    out.result.summary.iterations = 0;
    out.result.summary.initial_energy = {};
    out.result.summary.final_energy = {};
    out.result.summary.time_ms.clear();
  }
  out.result.metrics = compute_metrics(cm, out.uv);
  out.judged = out.result.metrics;
  out.min_area_scale = c.min_area_scale;
  out.projected = c.projected;
  return out;
}

}  // namespace unfold::internal
