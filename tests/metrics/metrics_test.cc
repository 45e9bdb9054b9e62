// Tests of unfold::compute_metrics / count_overlapping_faces against hand-made cases with
// known answers and against an independent reference written here (Eigen SVD, acos angles,
// std::set edges, brute-force polygon clipping for overlaps).
#include "unfold/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <set>
#include <utility>
#include <vector>

namespace unfold {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// Mesh builders.

// (nx+1) x (ny+1) vertices on z = 0 with spacing h; each cell as two triangles or one quad.
PolygonMesh grid(int nx, int ny, double h = 1.0, bool quads = false) {
  PolygonMesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.positions.push_back({i * h, j * h, 0.0});
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (quads) {
        m.add_face({a, b, c, d});
      } else if ((i + j) % 2 == 0) {  // alternate diagonals
        m.add_face({a, b, c});
        m.add_face({a, c, d});
      } else {
        m.add_face({a, b, d});
        m.add_face({b, c, d});
      }
    }
  }
  return m;
}

std::vector<Vec2d> project_xy(const PolygonMesh& m) {
  std::vector<Vec2d> uv;
  for (const Vec3d& p : m.positions) uv.push_back({p[0], p[1]});
  return uv;
}

// ---------------------------------------------------------------------------------------------
// Independent reference.

struct RefTri {
  int v[3];
  int face;
};

std::vector<RefTri> ref_triangles(const PolygonMesh& m) {
  std::vector<RefTri> out;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const int* p = m.face_begin(f);
    const int n = m.face_size(f);
    if (n == 3) out.push_back({{p[0], p[1], p[2]}, int(f)});
    if (n == 4) {
      out.push_back({{p[0], p[1], p[2]}, int(f)});
      out.push_back({{p[0], p[2], p[3]}, int(f)});
    }
    if (n > 4)
      for (int i = 1; i + 1 < n; ++i) out.push_back({{p[0], p[i], p[i + 1]}, int(f)});
  }
  return out;
}

Eigen::Vector3d E3(const Vec3d& p) { return {p[0], p[1], p[2]}; }
Eigen::Vector2d E2(const Vec2d& p) { return {p[0], p[1]}; }

double acos_angle(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return std::acos(std::clamp(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0));
}

// Reference for layouts without collapsed UV triangles (every 3D triangle non-degenerate
// unless `skip_degenerate`).
Metrics reference(const PolygonMesh& m, const std::vector<Vec2d>& uv) {
  Metrics r;
  r.faces = int(m.num_faces());
  std::set<int> used(m.face_indices.begin(), m.face_indices.end());
  r.vertices = int(used.size());
  std::vector<RefTri> tris;
  for (const RefTri& t : ref_triangles(m)) {
    const Eigen::Vector3d p0 = E3(m.positions[t.v[0]]), p1 = E3(m.positions[t.v[1]]),
                          p2 = E3(m.positions[t.v[2]]);
    if ((p1 - p0).cross(p2 - p0).norm() > 1e-9) tris.push_back(t);
  }
  double a3 = 0, auv = 0;
  std::set<int> flipped;
  for (const RefTri& t : tris) {
    const Eigen::Vector3d p0 = E3(m.positions[t.v[0]]), p1 = E3(m.positions[t.v[1]]),
                          p2 = E3(m.positions[t.v[2]]);
    Eigen::Matrix2d U;
    U << E2(uv[t.v[1]]) - E2(uv[t.v[0]]), E2(uv[t.v[2]]) - E2(uv[t.v[0]]);
    a3 += 0.5 * (p1 - p0).cross(p2 - p0).norm();
    auv += 0.5 * std::abs(U.determinant());
    if (U.determinant() <= 0) flipped.insert(t.face);
  }
  r.flipped_faces = int(flipped.size());
  const double s = a3 / auv;
  double asum = 0, amax = 0, rsum = 0, snum = 0, sden = 0, smax = 0;
  std::vector<double> qc;
  std::set<std::pair<int, int>> edges;
  for (const RefTri& t : tris) {
    Eigen::Matrix<double, 3, 2> X;
    Eigen::Matrix2d U;
    X << E3(m.positions[t.v[1]]) - E3(m.positions[t.v[0]]),
        E3(m.positions[t.v[2]]) - E3(m.positions[t.v[0]]);
    U << E2(uv[t.v[1]]) - E2(uv[t.v[0]]), E2(uv[t.v[2]]) - E2(uv[t.v[0]]);
    for (int k = 0; k < 3; ++k) {
      const int a = t.v[k], b = t.v[(k + 1) % 3], c = t.v[(k + 2) % 3];
      const double ang3 = acos_angle(E3(m.positions[b]) - E3(m.positions[a]),
                                     E3(m.positions[c]) - E3(m.positions[a]));
      const double anguv = acos_angle(E2(uv[b]) - E2(uv[a]), E2(uv[c]) - E2(uv[a]));
      asum += std::abs(anguv - ang3);
      amax = std::max(amax, std::abs(anguv - ang3));
      edges.insert({std::min(a, b), std::max(a, b)});
    }
    const double area3 = 0.5 * X.col(0).cross(X.col(1)).norm();
    const double areauv = 0.5 * std::abs(U.determinant()) * s;
    rsum += std::sqrt(std::min(areauv / area3, area3 / areauv));
    // UV -> 3D Jacobian after scaling UV lengths by sqrt(s).
    const Eigen::Matrix<double, 3, 2> M = X * (std::sqrt(s) * U).inverse();
    Eigen::JacobiSVD<Eigen::Matrix<double, 3, 2>> svd(M);
    const double G = svd.singularValues()(0), g = svd.singularValues()(1);
    snum += area3 * (G * G + g * g) / 2;
    sden += area3;
    smax = std::max(smax, G);
    qc.push_back(G / g);
  }
  const double nc = 3.0 * double(tris.size());
  r.angle_error_mean_rad = asum / nc;
  r.angle_error_max_rad = amax;
  r.area_ratio_mean = rsum / double(tris.size());
  r.stretch_l2 = std::sqrt(snum / sden);
  r.stretch_linf = smax;
  double qsum = 0;
  for (double q : qc) qsum += q;
  r.qc_mean = qsum / double(qc.size());
  std::sort(qc.begin(), qc.end());
  r.qc_p95 = qc[std::size_t(std::ceil(0.95 * double(qc.size()))) - 1];
  double lsum = 0;
  for (const auto& e : edges) {
    const double l3 = (E3(m.positions[e.first]) - E3(m.positions[e.second])).norm();
    const double luv = (E2(uv[e.first]) - E2(uv[e.second])).norm() * std::sqrt(s);
    lsum += std::min(l3 / luv, luv / l3);
  }
  r.length_ratio_mean = lsum / double(edges.size());
  return r;
}

// Area of the intersection of two triangles (any orientation), by Sutherland-Hodgman.
double intersection_area(std::vector<Eigen::Vector2d> a, std::vector<Eigen::Vector2d> b) {
  auto orient = [](std::vector<Eigen::Vector2d>& p) {
    const Eigen::Vector2d e1 = p[1] - p[0], e2 = p[2] - p[0];
    if (e1.x() * e2.y() - e1.y() * e2.x() < 0) std::swap(p[1], p[2]);
  };
  orient(a);
  orient(b);
  std::vector<Eigen::Vector2d> poly = a;
  for (int i = 0; i < 3 && !poly.empty(); ++i) {
    const Eigen::Vector2d c0 = b[i], c1 = b[(i + 1) % 3], d = c1 - c0;
    auto side = [&](const Eigen::Vector2d& p) {
      return d.x() * (p.y() - c0.y()) - d.y() * (p.x() - c0.x());
    };
    std::vector<Eigen::Vector2d> out;
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d& p = poly[k];
      const Eigen::Vector2d& q = poly[(k + 1) % poly.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0) out.push_back(p);
      if ((sp >= 0) != (sq >= 0)) out.push_back(p + (q - p) * (sp / (sp - sq)));
    }
    poly = out;
  }
  double area = 0;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Eigen::Vector2d& p = poly[k];
    const Eigen::Vector2d& q = poly[(k + 1) % poly.size()];
    area += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * std::abs(area);
}

// Faces with a triangle whose intersection with another face's triangle has an area above
// `rel` times the smaller of the two areas (collapsed triangles have no interior).
int brute_force_overlaps(const PolygonMesh& m, const std::vector<Vec2d>& uv, double rel) {
  const std::vector<RefTri> tris = ref_triangles(m);
  std::vector<std::vector<Eigen::Vector2d>> pts(tris.size());
  std::vector<double> area(tris.size());
  std::vector<bool> collapsed(tris.size());
  for (std::size_t i = 0; i < tris.size(); ++i) {
    for (int k = 0; k < 3; ++k) pts[i].push_back(E2(uv[tris[i].v[k]]));
    area[i] = intersection_area(pts[i], pts[i]);
    double longest = 0;
    for (int k = 0; k < 3; ++k)
      longest = std::max(longest, (pts[i][k] - pts[i][(k + 1) % 3]).norm());
    collapsed[i] = area[i] <= 1e-12 * longest * longest;
  }
  std::set<int> faces;
  for (std::size_t i = 0; i < tris.size(); ++i) {
    for (std::size_t j = i + 1; j < tris.size(); ++j) {
      if (tris[i].face == tris[j].face) continue;
      if (collapsed[i] || collapsed[j]) continue;  // no interior
      if (intersection_area(pts[i], pts[j]) > rel * std::min(area[i], area[j])) {
        faces.insert(tris[i].face);
        faces.insert(tris[j].face);
      }
    }
  }
  return int(faces.size());
}

void expect_metrics_near(const Metrics& got, const Metrics& want, double tol) {
  EXPECT_EQ(got.faces, want.faces);
  EXPECT_EQ(got.vertices, want.vertices);
  EXPECT_NEAR(got.angle_error_mean_rad, want.angle_error_mean_rad, tol);
  EXPECT_NEAR(got.angle_error_max_rad, want.angle_error_max_rad, tol);
  EXPECT_NEAR(got.area_ratio_mean, want.area_ratio_mean, tol);
  EXPECT_NEAR(got.length_ratio_mean, want.length_ratio_mean, tol);
  EXPECT_NEAR(got.stretch_l2, want.stretch_l2, tol * want.stretch_l2);
  EXPECT_NEAR(got.stretch_linf, want.stretch_linf, tol * want.stretch_linf);
  EXPECT_NEAR(got.qc_mean, want.qc_mean, tol * want.qc_mean);
  EXPECT_NEAR(got.qc_p95, want.qc_p95, tol * want.qc_p95);
  EXPECT_EQ(got.flipped_faces, want.flipped_faces);
}

void expect_isometric(const Metrics& m) {
  EXPECT_NEAR(m.angle_error_mean_rad, 0, 1e-12);
  EXPECT_NEAR(m.angle_error_max_rad, 0, 1e-12);
  EXPECT_NEAR(m.area_ratio_mean, 1, 1e-12);
  EXPECT_NEAR(m.length_ratio_mean, 1, 1e-12);
  EXPECT_NEAR(m.stretch_l2, 1, 1e-12);
  EXPECT_NEAR(m.stretch_linf, 1, 1e-12);
  EXPECT_NEAR(m.qc_mean, 1, 1e-12);
  EXPECT_NEAR(m.qc_p95, 1, 1e-12);
  EXPECT_EQ(m.flipped_faces, 0);
  EXPECT_EQ(m.overlapping_faces, 0);
}

// ---------------------------------------------------------------------------------------------
// Hand-made cases with known answers.

TEST(Metrics, IdentityOfPlanarTriangleGrid) {
  const PolygonMesh m = grid(6, 4, 0.5);
  const Metrics r = compute_metrics(m, project_xy(m));
  EXPECT_EQ(r.faces, 48);
  EXPECT_EQ(r.vertices, 35);
  expect_isometric(r);
}

TEST(Metrics, IdentityOfQuadsAndPolygons) {
  PolygonMesh m = grid(3, 3, 1.0, /*quads=*/true);
  // A regular hexagon next to the grid (fanned from corner 0), and an unreferenced vertex.
  const int base = int(m.positions.size());
  std::vector<int> hex;
  for (int k = 0; k < 6; ++k) {
    m.positions.push_back({10 + std::cos(k * kPi / 3), std::sin(k * kPi / 3), 0});
    hex.push_back(base + k);
  }
  m.add_face(hex);
  m.positions.push_back({100, 100, 0});
  const Metrics r = compute_metrics(m, project_xy(m));
  EXPECT_EQ(r.faces, 10);
  EXPECT_EQ(r.vertices, 16 + 6);
  expect_isometric(r);
}

TEST(Metrics, SimilarityIsNormalisedAway) {
  const PolygonMesh m = grid(5, 5, 1.0);
  std::vector<Vec2d> uv;
  const double c = std::cos(0.7), s = std::sin(0.7);
  for (const Vec3d& p : m.positions) {
    uv.push_back({3.5 * (c * p[0] - s * p[1]) + 10, 3.5 * (s * p[0] + c * p[1]) - 4});
  }
  expect_isometric(compute_metrics(m, uv));
}

TEST(Metrics, PlanarGridIn3dIsRotatedAway) {
  // The same grid tilted in 3D, mapped to its original plane coordinates.
  PolygonMesh m = grid(4, 4, 1.0);
  const std::vector<Vec2d> uv = project_xy(m);
  for (Vec3d& p : m.positions) {
    const double x = p[0], y = p[1];
    p = {x * 0.6, y, x * 0.8};  // an isometry of the xy-plane into 3D
  }
  expect_isometric(compute_metrics(m, uv));
}

TEST(Metrics, AffineStretchClosedForm) {
  // uv = diag(2,1) (x,y). After area normalisation the 3D->UV map is diag(sqrt2, 1/sqrt2), so
  // UV->3D has Gamma = sqrt2, gamma = 1/sqrt2, qc = 2, L2 = sqrt((2 + 1/2)/2).
  const int n = 6;
  const PolygonMesh m = grid(n, n, 1.0);
  std::vector<Vec2d> uv;
  for (const Vec3d& p : m.positions) uv.push_back({2 * p[0], p[1]});
  const Metrics r = compute_metrics(m, uv);
  EXPECT_NEAR(r.qc_mean, 2, 1e-12);
  EXPECT_NEAR(r.qc_p95, 2, 1e-12);
  EXPECT_NEAR(r.stretch_l2, std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(r.stretch_linf, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.area_ratio_mean, 1, 1e-12);
  // Edges: n(n+1) horizontal and n(n+1) vertical (ratio 1/sqrt2 each), n^2 diagonals
  // (3D sqrt2, UV sqrt5/sqrt2: ratio sqrt(4/5)).
  const double h = n * (n + 1.0), d = n * n;
  EXPECT_NEAR(r.length_ratio_mean, (2 * h / std::sqrt(2.0) + d * std::sqrt(0.8)) / (2 * h + d),
              1e-12);
  // Right isosceles triangles: the right angle becomes acos(0) still if the legs are axis
  // aligned (yes: legs are along x and y), the two 45-degree angles become atan(1/2), atan(2).
  const double e =
      (0 + std::abs(std::atan(0.5) - kPi / 4) + std::abs(std::atan(2.0) - kPi / 4)) / 3;
  EXPECT_NEAR(r.angle_error_mean_rad, e, 1e-12);
  EXPECT_NEAR(r.angle_error_max_rad, std::atan(2.0) - kPi / 4, 1e-12);
  EXPECT_EQ(r.flipped_faces, 0);
  EXPECT_EQ(r.overlapping_faces, 0);
  expect_metrics_near(r, reference(m, uv), 1e-10);
}

TEST(Metrics, MirroredLayoutIsAllFlipped) {
  const PolygonMesh m = grid(4, 3, 1.0);
  std::vector<Vec2d> uv;
  for (const Vec3d& p : m.positions) uv.push_back({-p[0], p[1]});
  const Metrics r = compute_metrics(m, uv);
  EXPECT_EQ(r.flipped_faces, r.faces);
  EXPECT_EQ(r.overlapping_faces, 0);  // a mirror is still one-to-one
  // Unsigned angles, absolute areas: the mirror is otherwise an isometry.
  EXPECT_NEAR(r.angle_error_mean_rad, 0, 1e-12);
  EXPECT_NEAR(r.area_ratio_mean, 1, 1e-12);
  EXPECT_NEAR(r.length_ratio_mean, 1, 1e-12);
  EXPECT_NEAR(r.stretch_l2, 1, 1e-12);
  EXPECT_NEAR(r.qc_mean, 1, 1e-12);
}

TEST(Metrics, OneFlippedQuadCountsItsFace) {
  PolygonMesh m = grid(2, 1, 1.0, /*quads=*/true);
  std::vector<Vec2d> uv = project_xy(m);
  uv[5] = {2.2, -0.5};  // corner (2,1) of the right quad dragged below its base: (1,2,5) flips
  const Metrics r = compute_metrics(m, uv);
  EXPECT_EQ(r.flipped_faces, 1);
}

TEST(Metrics, SkipsDegenerate3dTriangles) {
  PolygonMesh m = grid(3, 3, 1.0);
  std::vector<Vec2d> uv;
  for (const Vec3d& p : m.positions) uv.push_back({2 * p[0], p[1] + 0.1 * p[0] * p[0]});
  const Metrics clean = compute_metrics(m, uv);
  // A zero-area sliver on three collinear new vertices, mapped to a non-degenerate triangle.
  const int b = int(m.positions.size());
  m.positions.push_back({20, 0, 0});
  m.positions.push_back({21, 0, 0});
  m.positions.push_back({22, 0, 0});
  uv.push_back({20, 0});
  uv.push_back({21, 0});
  uv.push_back({21, 1});
  m.add_face({b, b + 1, b + 2});
  const Metrics r = compute_metrics(m, uv);
  EXPECT_EQ(r.faces, clean.faces + 1);
  EXPECT_EQ(r.vertices, clean.vertices + 3);
  EXPECT_DOUBLE_EQ(r.angle_error_mean_rad, clean.angle_error_mean_rad);
  EXPECT_DOUBLE_EQ(r.area_ratio_mean, clean.area_ratio_mean);
  EXPECT_DOUBLE_EQ(r.length_ratio_mean, clean.length_ratio_mean);
  EXPECT_DOUBLE_EQ(r.stretch_l2, clean.stretch_l2);
  EXPECT_DOUBLE_EQ(r.qc_mean, clean.qc_mean);
  EXPECT_EQ(r.flipped_faces, clean.flipped_faces);
  for (double x : {r.angle_error_mean_rad, r.area_ratio_mean, r.stretch_l2, r.qc_mean, r.qc_p95})
    EXPECT_TRUE(std::isfinite(x));
}

TEST(Metrics, CollapsedUvTriangleIsFiniteAndFlipped) {
  const PolygonMesh m = grid(2, 2, 1.0);
  std::vector<Vec2d> uv = project_xy(m);
  uv[4] = uv[0];  // centre vertex onto a corner: some triangles collapse to segments
  const Metrics r = compute_metrics(m, uv);
  EXPECT_GT(r.flipped_faces, 0);
  EXPECT_TRUE(std::isfinite(r.stretch_l2));
  EXPECT_TRUE(std::isfinite(r.stretch_linf));
  EXPECT_TRUE(std::isfinite(r.qc_mean));
  EXPECT_GE(r.stretch_linf, 1e11);
  EXPECT_GE(r.qc_p95, 1e11);
  EXPECT_LT(r.area_ratio_mean, 1);
}

TEST(Metrics, QcPercentileIsNearestRank) {
  // N disjoint right triangles, k of them stretched by diag(3,1) (qc 3), the rest isometric.
  auto build = [](int n, int k, PolygonMesh* m, std::vector<Vec2d>* uv) {
    for (int t = 0; t < n; ++t) {
      const int b = int(m->positions.size());
      const double x = 5.0 * t;
      m->positions.push_back({x, 0, 0});
      m->positions.push_back({x + 1, 0, 0});
      m->positions.push_back({x, 1, 0});
      const double sx = t < k ? 3 : 1;
      uv->push_back({x, 0});
      uv->push_back({x + sx, 0});
      uv->push_back({x, 1});
      m->add_face({b, b + 1, b + 2});
    }
  };
  {
    PolygonMesh m;
    std::vector<Vec2d> uv;
    build(20, 1, &m, &uv);  // rank ceil(19) = 19: an isometric one
    const Metrics r = compute_metrics(m, uv);
    EXPECT_NEAR(r.qc_p95, 1, 1e-12);
    EXPECT_NEAR(r.qc_mean, (19 + 3) / 20.0, 1e-12);
  }
  {
    PolygonMesh m;
    std::vector<Vec2d> uv;
    build(20, 2, &m, &uv);  // the 19th smallest is now stretched
    EXPECT_NEAR(compute_metrics(m, uv).qc_p95, 3, 1e-12);
  }
}

TEST(Metrics, CurvedMeshMatchesReference) {
  // A bumpy height field mapped by a smooth, non-affine, orientation-preserving layout.
  PolygonMesh m = grid(12, 9, 0.25);
  std::vector<Vec2d> uv;
  for (Vec3d& p : m.positions) {
    const double x = p[0], y = p[1];
    p[2] = 0.3 * std::sin(2 * x) * std::cos(3 * y);
    uv.push_back({x + 0.1 * std::sin(2 * y), 0.7 * y + 0.05 * x * x});
  }
  // A convex pentagon beside it (fanned from its first corner).
  const int b = int(m.positions.size());
  m.positions.push_back({-1.5, 0, 0.1});
  m.positions.push_back({-0.7, 0, 0});
  m.positions.push_back({-0.6, 1, 0.3});
  m.positions.push_back({-1.6, 0.8, 0});
  m.positions.push_back({-2.5, 0.4, 0.2});
  uv.push_back({-1.5, 0});
  uv.push_back({-0.75, 0.05});
  uv.push_back({-0.6, 1});
  uv.push_back({-1.5, 0.9});
  uv.push_back({-2.3, 0.5});
  m.add_face({b, b + 1, b + 2, b + 3, b + 4});
  const Metrics r = compute_metrics(m, uv);
  expect_metrics_near(r, reference(m, uv), 1e-10);
  EXPECT_EQ(r.overlapping_faces, 0);
  EXPECT_GT(r.angle_error_mean_rad, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Overlaps.

PolygonMesh soup(const std::vector<std::array<Vec2d, 3>>& tris, std::vector<Vec2d>* uv) {
  PolygonMesh m;
  uv->clear();
  for (const auto& t : tris) {
    const int b = int(m.positions.size());
    for (const Vec2d& p : t) {
      m.positions.push_back({p[0], p[1], 0});
      uv->push_back(p);
    }
    m.add_face({b, b + 1, b + 2});
  }
  return m;
}

TEST(Overlap, TwoSeparateOverlappingTriangles) {
  std::vector<Vec2d> uv;
  const PolygonMesh m = soup({{{{0, 0}, {2, 0}, {0, 2}}}, {{{0.5, 0.5}, {3, 0.5}, {0.5, 3}}}}, &uv);
  EXPECT_EQ(count_overlapping_faces(m, uv), 2);
  EXPECT_EQ(compute_metrics(m, uv).overlapping_faces, 2);
}

TEST(Overlap, ContainedAndIdenticalTriangles) {
  std::vector<Vec2d> uv;
  EXPECT_EQ(count_overlapping_faces(
                soup({{{{0, 0}, {4, 0}, {0, 4}}}, {{{0.5, 0.5}, {1, 0.5}, {0.5, 1}}}}, &uv), uv),
            2);
  EXPECT_EQ(count_overlapping_faces(
                soup({{{{0, 0}, {1, 0}, {0, 1}}}, {{{0, 0}, {1, 0}, {0, 1}}}}, &uv), uv),
            2);
  // Star of David: no vertex of either inside the other, edges cross.
  EXPECT_EQ(count_overlapping_faces(soup({{{{0, 1}, {-0.866, -0.5}, {0.866, -0.5}}},
                                          {{{0, -1}, {0.866, 0.5}, {-0.866, 0.5}}}},
                                         &uv),
                                    uv),
            2);
}

TEST(Overlap, TouchingTrianglesDoNotCount) {
  std::vector<Vec2d> uv;
  // Collinear touching edges without shared vertices (a T-junction), and a vertex on an edge.
  EXPECT_EQ(count_overlapping_faces(
                soup({{{{0, 0}, {2, 0}, {0, 2}}}, {{{0.5, 0}, {1.5, -1}, {1.5, 0}}}}, &uv), uv),
            0);
  EXPECT_EQ(count_overlapping_faces(
                soup({{{{0, 0}, {2, 0}, {0, 2}}}, {{{1, 1}, {2, 1}, {2, 2}}}}, &uv), uv),
            0);
  // Disjoint, with overlapping bounding boxes.
  EXPECT_EQ(count_overlapping_faces(
                soup({{{{0, 0}, {2, 0}, {0, 2}}}, {{{2, 2}, {1.1, 2}, {2, 1.1}}}}, &uv), uv),
            0);
}

// A vertex pushed 1e-7 past a neighbour's edge (what rounding to 32-bit floats does to a vertex
// that lies on it): an overlap of doubles, touching for UVs stored as floats (rounding 2^-24).
TEST(Overlap, FloatRoundingPenetrationIsTouching) {
  std::vector<Vec2d> uv;
  const PolygonMesh m = soup({{{{0.5, 0.5}, {0.9, 0.5}, {0.5, 0.9}}}, {{{0.7, 0.5 + 1e-7}, {0.8, 0.2}, {0.9, 0.45}}}}, &uv);
  EXPECT_EQ(compute_metrics(m, uv).overlapping_faces, 2);
  EXPECT_EQ(compute_metrics(m, uv, 0x1p-24).overlapping_faces, 0);
  // Deeper than the rounding: still an overlap.
  const PolygonMesh deep = soup({{{{0.5, 0.5}, {0.9, 0.5}, {0.5, 0.9}}}, {{{0.7, 0.5 + 1e-5}, {0.8, 0.2}, {0.9, 0.45}}}}, &uv);
  EXPECT_EQ(compute_metrics(deep, uv, 0x1p-24).overlapping_faces, 2);
}

TEST(Overlap, AdjacentTrianglesDoNot) {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {-1, -0.2, 0}, {-0.3, -1, 0}};
  m.add_face({0, 1, 2});
  m.add_face({1, 3, 2});  // shares edge 1-2
  m.add_face({0, 4, 5});  // shares vertex 0 only
  EXPECT_EQ(count_overlapping_faces(m, project_xy(m)), 0);
  EXPECT_EQ(count_overlapping_faces(grid(20, 20), project_xy(grid(20, 20))), 0);
  EXPECT_EQ(count_overlapping_faces(grid(7, 5, 1.0, true), project_xy(grid(7, 5, 1.0, true))), 0);
}

TEST(Overlap, FoldedNeighbourSharingAnEdge) {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.3, 1, 0}, {0.5, -1, 0}};
  m.add_face({0, 1, 2});
  m.add_face({1, 0, 3});
  std::vector<Vec2d> uv = project_xy(m);
  EXPECT_EQ(count_overlapping_faces(m, uv), 0);
  uv[3] = {0.6, 0.5};  // fold the second triangle over the first
  EXPECT_EQ(count_overlapping_faces(m, uv), 2);
  const Metrics r = compute_metrics(m, uv);
  EXPECT_EQ(r.overlapping_faces, 2);
  EXPECT_EQ(r.flipped_faces, 1);
}

TEST(Overlap, NeighbourSharingAVertexOverlapsBeyondIt) {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {1, 0.2, 0}, {0.2, 1, 0}};
  m.add_face({0, 1, 2});
  m.add_face({0, 3, 4});  // shares vertex 0, lies inside the first
  EXPECT_EQ(count_overlapping_faces(m, project_xy(m)), 2);
}

TEST(Overlap, TrianglesOfOneFaceAreNotComparedWithEachOther) {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  m.add_face({0, 1, 2, 3});
  std::vector<Vec2d> uv = project_xy(m);
  uv[3] = {1.5, 0.5};  // (0,2,3) folds over (0,1,2) inside the same face
  EXPECT_EQ(count_overlapping_faces(m, uv), 0);
  EXPECT_EQ(compute_metrics(m, uv).flipped_faces, 1);
}

TEST(Overlap, RandomSoupMatchesBruteForce) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> pos(0, 20), off(-1.5, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<std::array<Vec2d, 3>> tris;
    for (int i = 0; i < 150; ++i) {
      const double x = pos(rng), y = pos(rng);
      tris.push_back({{{x, y}, {x + off(rng), y + off(rng)}, {x + off(rng), y + off(rng)}}});
    }
    std::vector<Vec2d> uv;
    const PolygonMesh m = soup(tris, &uv);
    EXPECT_EQ(count_overlapping_faces(m, uv), brute_force_overlaps(m, uv, 1e-9)) << trial;
  }
}

TEST(Overlap, MultiScaleSoupMatchesBruteForce) {
  // Triangle sizes spanning six orders of magnitude (a small triangle under a big one must be
  // found although they live on different grid levels).
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> pos(0, 12), unit(-1, 1), logsize(-4, 0.7);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<std::array<Vec2d, 3>> tris;
    for (int i = 0; i < 200; ++i) {
      const double x = pos(rng), y = pos(rng), h = std::pow(10.0, logsize(rng));
      tris.push_back({{{x, y},
                       {x + h * unit(rng), y + h * unit(rng)},
                       {x + h * unit(rng), y + h * unit(rng)}}});
    }
    std::vector<Vec2d> uv;
    const PolygonMesh m = soup(tris, &uv);
    const int got = count_overlapping_faces(m, uv);
    EXPECT_GT(got, 10);
    EXPECT_LT(got, 190);
    EXPECT_EQ(got, brute_force_overlaps(m, uv, 1e-9)) << trial;
  }
}

TEST(Overlap, ExponentialScaleLayout) {
  // uv = exp(k z) on a strip: a conformal, injective layout whose triangle sizes vary by e^12
  // (like free-boundary LSCM on a sack-shaped disc). A single flat grid goes quadratic here.
  const int nx = 700, ny = 180;
  PolygonMesh m;
  std::vector<Vec2d> uv;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = double(i) / nx, y = 0.25 * double(j) / ny;
      m.positions.push_back({x, y, 0});
      const double r = std::exp(12 * x), t = 12 * y;  // angle up to 3 rad: no wrap-around
      uv.push_back({r * std::cos(t), r * std::sin(t)});
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      m.add_face({a, b, c});
      m.add_face({a, c, d});
    }
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(count_overlapping_faces(m, uv), 0);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("count_overlapping_faces, %zu triangles over scales e^12: %.3f s\n", m.num_faces(),
              s);
  // Fold one small-scale vertex over its neighbours.
  uv[50 * (nx + 1) + 20] = uv[52 * (nx + 1) + 23];
  EXPECT_GT(count_overlapping_faces(m, uv), 0);
}

TEST(Overlap, DraggedVertexInGridMatchesBruteForce) {
  const PolygonMesh m = grid(8, 8, 1.0);
  for (const Vec2d& target : {Vec2d{5.3, 4.6}, Vec2d{7.9, 0.1}, Vec2d{2.5, 6.5}}) {
    std::vector<Vec2d> uv = project_xy(m);
    uv[4 * 9 + 3] = target;  // vertex (3,4) dragged across its neighbours
    const int got = count_overlapping_faces(m, uv);
    EXPECT_GT(got, 0);
    EXPECT_EQ(got, brute_force_overlaps(m, uv, 1e-9)) << target[0] << "," << target[1];
  }
}

TEST(Overlap, FarApartClustersAndAHugeTriangle) {
  // Sparse layout (grid capped by cell count) plus one triangle covering everything.
  std::vector<std::array<Vec2d, 3>> tris;
  for (int i = 0; i < 50; ++i) {
    const double x = 1e6 * (i % 7), y = 1e5 * (i / 7);
    tris.push_back({{{x, y}, {x + 1, y}, {x, y + 1}}});
  }
  std::vector<Vec2d> uv;
  PolygonMesh m = soup(tris, &uv);
  EXPECT_EQ(count_overlapping_faces(m, uv), 0);
  tris.push_back({{{-1e7, -1e7}, {3e7, -1e7}, {-1e7, 3e7}}});
  m = soup(tris, &uv);
  EXPECT_EQ(count_overlapping_faces(m, uv), 51);
}

TEST(Overlap, NonFiniteUvDoesNotCrash) {
  std::vector<Vec2d> uv;
  const PolygonMesh m = soup({{{{0, 0}, {2, 0}, {0, 2}}}, {{{0.5, 0.5}, {3, 0.5}, {0.5, 3}}}}, &uv);
  uv[0] = {std::nan(""), 0};
  EXPECT_EQ(count_overlapping_faces(m, uv), 0);
  const Metrics r = compute_metrics(m, uv);
  EXPECT_EQ(r.flipped_faces, 1);
}

// Scale check on a million triangles. Timings are printed for information only: speed goals
// live in bench/, not in unit tests (the machine is shared and noisy).
TEST(Overlap, MillionTriangles) {
  if (std::getenv("UNFOLD_SMALL_TESTS")) GTEST_SKIP() << "large mesh skipped in the sanitizer run";
  const PolygonMesh m = grid(708, 707, 1.0);  // 1,001,112 triangles
  std::vector<Vec2d> uv = project_xy(m);
  // Jitter interior vertices a little (still flip-free), then fold one vertex.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> j(-0.2, 0.2);
  for (int y = 1; y < 707; ++y)
    for (int x = 1; x < 708; ++x) {
      uv[y * 709 + x][0] += j(rng);
      uv[y * 709 + x][1] += j(rng);
    }
  auto t0 = std::chrono::steady_clock::now();
  const Metrics clean = compute_metrics(m, uv);
  auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ(clean.faces, 1001112);
  EXPECT_EQ(clean.flipped_faces, 0);
  EXPECT_EQ(clean.overlapping_faces, 0);
  uv[300 * 709 + 300] = {303.5, 300.5};
  const int folded = count_overlapping_faces(m, uv);
  auto t2 = std::chrono::steady_clock::now();
  EXPECT_GT(folded, 0);
  const double metrics_s = std::chrono::duration<double>(t1 - t0).count();
  const double overlap_s = std::chrono::duration<double>(t2 - t1).count();
  std::printf("compute_metrics 1M triangles: %.3f s; count_overlapping_faces: %.3f s\n", metrics_s,
              overlap_s);
}

}  // namespace
}  // namespace unfold
