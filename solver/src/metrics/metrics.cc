// Distortion metrics of a UV layout (method.md §8; Sander, Snyder, Gortler, Hoppe 2001).
//
// Everything is measured on the triangles the solver uses (triangles as given, quads split
// (0,1,2)+(0,2,3), larger polygons fanned from their first corner). Triangles whose 3D area is
// zero (relative to their longest edge) have no meaningful ratio and are skipped by every
// per-triangle metric, by the area normalisation and by the flip count. Triangles referencing an
// index outside `mesh.positions` or `uv` are skipped as well.
//
// Angles are unsigned (a mirrored triangle has the same corner angles); flipped triangles are
// counted separately, and their |UV area| enters the area ratios and stretch.
//
// Single-threaded and deterministic. The unique-edge pass and the overlap broad phase sort
// (O(n log n) with a tiny constant); the overlap narrow phase is O(n) expected for layouts
// without pathological pile-ups (a hierarchy of uniform grids, see count_overlaps).
#include "unfold/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "metrics/uv_overlaps.h"
#include "trace.h"

namespace unfold {
namespace {

// Stand-in for an infinite distortion (collapsed UV triangle): finite so it survives JSON.
constexpr double kLarge = 1e12;
// A 3D triangle is degenerate when twice its area is below this times its longest edge squared.
constexpr double kDegenerate3d = 1e-12;

struct Tri {
  int v[3];
  int face;
};

double dot3(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d sub3(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d cross3(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm3(const Vec3d& a) { return std::sqrt(dot3(a, a)); }
Vec2d sub2(const Vec2d& a, const Vec2d& b) { return {a[0] - b[0], a[1] - b[1]}; }
double cross2(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }
double dot2(const Vec2d& a, const Vec2d& b) { return a[0] * b[0] + a[1] * b[1]; }
double norm2(const Vec2d& a) { return std::hypot(a[0], a[1]); }

// Twice the signed UV area, positive = counter-clockwise.
double signed_area2(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
}

// Unsigned angle between two vectors, robust near 0 and pi (0 for a zero vector).
double angle3(const Vec3d& a, const Vec3d& b) {
  return std::atan2(norm3(cross3(a, b)), dot3(a, b));
}
double angle2(const Vec2d& a, const Vec2d& b) {
  return std::atan2(std::fabs(cross2(a, b)), dot2(a, b));
}

// Triangulates every face whose indices are valid for both `num_positions` and `num_uv`.
std::vector<Tri> triangulate(const PolygonMesh& mesh, std::size_t num_positions,
                             std::size_t num_uv) {
  std::vector<Tri> tris;
  tris.reserve(mesh.face_indices.size());
  const std::size_t limit = std::min(num_positions, num_uv);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int n = mesh.face_size(f);
    if (n < 3) continue;
    const int* idx = mesh.face_begin(f);
    bool valid = true;
    for (int i = 0; i < n; ++i) {
      if (idx[i] < 0 || static_cast<std::size_t>(idx[i]) >= limit) valid = false;
    }
    if (!valid) continue;
    for (int i = 1; i + 1 < n; ++i) {  // n == 4 gives (0,1,2) + (0,2,3)
      tris.push_back(Tri{{idx[0], idx[i], idx[i + 1]}, static_cast<int>(f)});
    }
  }
  return tris;
}

// Singular values s1 >= s2 >= 0 of the 2x2 matrix [[a, b], [c, d]].
void singular_values_2x2(double a, double b, double c, double d, double* s1, double* s2) {
  const double e = 0.5 * (a + d), f = 0.5 * (a - d), g = 0.5 * (c + b), h = 0.5 * (c - b);
  const double q = std::hypot(e, h), r = std::hypot(f, g);
  *s1 = q + r;
  // |det| / s1 keeps s2 accurate when it is tiny compared with s1.
  *s2 = *s1 > 0 ? std::fabs(a * d - b * c) / *s1 : 0.0;
  if (*s2 > *s1) *s2 = *s1;
}

// The overlap test (uv_overlaps.cc) on the triangles of the metrics.
int count_overlaps(const PolygonMesh& mesh, const std::vector<Tri>& tris,
                   const std::vector<Vec2d>& uv, double uv_rounding) {
  std::vector<internal::OverlapTriangle> ot;
  ot.reserve(tris.size());
  for (const Tri& t : tris) ot.push_back({{t.v[0], t.v[1], t.v[2]}, t.face});
  int count = 0;
  for (char o : internal::overlapping_faces(mesh.num_faces(), ot, uv, uv_rounding, false))
    count += o;
  return count;
}

}  // namespace

int count_overlapping_faces(const PolygonMesh& mesh, const std::vector<Vec2d>& uv) {
  const std::vector<Tri> tris =
      triangulate(mesh, std::numeric_limits<std::size_t>::max(), uv.size());
  return count_overlaps(mesh, tris, uv, 0);
}

Metrics compute_metrics(const PolygonMesh& mesh, const std::vector<Vec2d>& uv, double uv_rounding,
                        Overlaps overlaps) {
  Metrics m;
  m.faces = static_cast<int>(mesh.num_faces());
  {
    std::vector<char> used(mesh.num_vertices(), 0);
    for (int i : mesh.face_indices) {
      if (i >= 0 && static_cast<std::size_t>(i) < used.size() && !used[i]) {
        used[i] = 1;
        ++m.vertices;
      }
    }
  }
  const std::vector<Tri> tris = triangulate(mesh, mesh.num_vertices(), uv.size());

  // Pass 1: 3D areas, degeneracy, flips, totals for the area normalisation.
  const std::size_t nt = tris.size();
  std::vector<double> area3(nt), area_uv(nt);  // area_uv signed
  std::vector<char> valid(nt, 0);
  std::vector<char> flipped(mesh.num_faces(), 0);
  double total3 = 0, total_uv = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    const Vec3d& p0 = mesh.positions[tris[t].v[0]];
    const Vec3d& p1 = mesh.positions[tris[t].v[1]];
    const Vec3d& p2 = mesh.positions[tris[t].v[2]];
    const Vec3d e0 = sub3(p1, p0), e1 = sub3(p2, p1), e2 = sub3(p0, p2);
    const double lmax2 = std::max({dot3(e0, e0), dot3(e1, e1), dot3(e2, e2)});
    const double a2 = norm3(cross3(e0, sub3(p2, p0)));
    if (!(a2 > kDegenerate3d * lmax2) || !std::isfinite(a2)) continue;
    valid[t] = 1;
    area3[t] = 0.5 * a2;
    const double s2 = signed_area2(uv[tris[t].v[0]], uv[tris[t].v[1]], uv[tris[t].v[2]]);
    area_uv[t] = 0.5 * s2;
    if (!(s2 > 0)) flipped[tris[t].face] = 1;  // NaN counts as flipped
    total3 += area3[t];
    if (std::isfinite(s2)) total_uv += std::fabs(area_uv[t]);
  }
  for (char f : flipped) m.flipped_faces += f;
  if (overlaps == Overlaps::kCount) {
    internal::TraceTimer t1("metrics overlaps");
    m.overlapping_faces = count_overlaps(mesh, tris, uv, uv_rounding);
  }

  // UV areas are multiplied by `scale`, UV lengths by `lscale` = sqrt(scale).
  const double scale = total_uv > 0 && total3 > 0 ? total3 / total_uv : 1.0;
  const double lscale = std::sqrt(scale);

  // Pass 2: per-triangle angle, area, stretch and quasi-conformal distortion.
  double angle_sum = 0, angle_max = 0;
  std::size_t corners = 0;
  double area_ratio_sum = 0;
  double stretch_num = 0, stretch_den = 0, stretch_max = 0;
  std::vector<double> qc;
  qc.reserve(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    if (!valid[t]) continue;
    const Vec3d* p[3] = {&mesh.positions[tris[t].v[0]], &mesh.positions[tris[t].v[1]],
                         &mesh.positions[tris[t].v[2]]};
    const Vec2d* q[3] = {&uv[tris[t].v[0]], &uv[tris[t].v[1]], &uv[tris[t].v[2]]};

    for (int k = 0; k < 3; ++k) {
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      const double a3d = angle3(sub3(*p[a], *p[k]), sub3(*p[b], *p[k]));
      double auv = angle2(sub2(*q[a], *q[k]), sub2(*q[b], *q[k]));
      if (!std::isfinite(auv)) auv = 0;
      const double err = std::fabs(auv - a3d);
      angle_sum += err;
      angle_max = std::max(angle_max, err);
      ++corners;
    }

    const double a_uv = std::fabs(area_uv[t]) * scale;
    double ratio = 0;
    if (a_uv > 0 && std::isfinite(a_uv)) {
      const double r = a_uv / area3[t];
      ratio = std::sqrt(std::min(r, 1.0 / r));
    }
    area_ratio_sum += ratio;

    // Jacobian J of the 3D -> UV map in an orthonormal frame of the 3D triangle:
    // P1 = (l1, 0), P2 = (px, py); J [P1 P2] = [U1 U2].
    const Vec3d e1 = sub3(*p[1], *p[0]), e2 = sub3(*p[2], *p[0]);
    const double l1 = norm3(e1);
    const double px = dot3(e2, e1) / l1;
    const double py = 2.0 * area3[t] / l1;
    const Vec2d u1 = sub2(*q[1], *q[0]), u2 = sub2(*q[2], *q[0]);
    const double j00 = lscale * u1[0] / l1, j10 = lscale * u1[1] / l1;
    const double j01 = lscale * (u2[0] * l1 - u1[0] * px) / (l1 * py);
    const double j11 = lscale * (u2[1] * l1 - u1[1] * px) / (l1 * py);
    double s1 = 0, s2 = 0;
    singular_values_2x2(j00, j01, j10, j11, &s1, &s2);
    double q_t = kLarge, big = kLarge, small = kLarge;  // UV->3D singular values Gamma, gamma
    if (std::isfinite(s1) && std::isfinite(s2) && s2 > 0 && s1 < kLarge * s2) {
      q_t = s1 / s2;
      big = std::min(kLarge, 1.0 / s2);
      small = std::min(kLarge, 1.0 / s1);
    } else if (std::isfinite(s1) && s1 > 0) {
      small = std::min(kLarge, 1.0 / s1);
    }
    qc.push_back(q_t);
    stretch_num += area3[t] * 0.5 * (big * big + small * small);
    stretch_den += area3[t];
    stretch_max = std::max(stretch_max, big);
  }
  const std::size_t nvalid = qc.size();
  if (corners > 0) {
    m.angle_error_mean_rad = angle_sum / static_cast<double>(corners);
    m.angle_error_max_rad = angle_max;
  }
  if (nvalid > 0) {
    m.area_ratio_mean = area_ratio_sum / static_cast<double>(nvalid);
    m.stretch_l2 = stretch_den > 0 ? std::sqrt(stretch_num / stretch_den) : 0;
    m.stretch_linf = stretch_max;
    double qsum = 0;
    for (double v : qc) qsum += v;
    m.qc_mean = qsum / static_cast<double>(nvalid);
    // Nearest rank: the ceil(0.95 N)-th smallest value.
    const std::size_t rank =
        static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(nvalid)));
    const std::size_t k = std::min(nvalid, std::max<std::size_t>(1, rank)) - 1;
    std::nth_element(qc.begin(), qc.begin() + static_cast<std::ptrdiff_t>(k), qc.end());
    m.qc_p95 = qc[k];
  }

  // Pass 3: unique undirected edges of the non-degenerate triangles.
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * nvalid);
  for (std::size_t t = 0; t < nt; ++t) {
    if (!valid[t]) continue;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = static_cast<std::uint32_t>(tris[t].v[k]);
      const std::uint32_t b = static_cast<std::uint32_t>(tris[t].v[(k + 1) % 3]);
      edges.push_back((static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b));
    }
  }
  // Sorted by a least-significant-digit radix sort (16-bit digits; the order std::sort gave,
  // so the same sums), a third of std::sort's time on the 3M edges of the 1M-face disc.
  {
    std::vector<std::uint64_t> buffer(edges.size());
    std::vector<std::size_t> count(std::size_t{1} << 16);
    for (int shift = 0; shift < 64 && !edges.empty(); shift += 16) {
      std::fill(count.begin(), count.end(), 0);
      for (std::uint64_t e : edges) ++count[(e >> shift) & 0xffff];
      if (count[(edges.front() >> shift) & 0xffff] == edges.size()) continue;  // one digit
      std::size_t sum = 0;
      for (std::size_t& c : count) {
        const std::size_t here = c;
        c = sum;
        sum += here;
      }
      for (std::uint64_t e : edges) buffer[count[(e >> shift) & 0xffff]++] = e;
      edges.swap(buffer);
    }
  }
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  double length_sum = 0;
  std::size_t nedges = 0;
  for (std::uint64_t e : edges) {
    const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
    const double l3 = norm3(sub3(mesh.positions[a], mesh.positions[b]));
    if (!(l3 > 0)) continue;
    const double luv = norm2(sub2(uv[a], uv[b])) * lscale;
    double r = 0;
    if (luv > 0 && std::isfinite(luv)) r = std::min(luv / l3, l3 / luv);
    length_sum += r;
    ++nedges;
  }
  if (nedges > 0) m.length_ratio_mean = length_sum / static_cast<double>(nedges);
  return m;
}

}  // namespace unfold
