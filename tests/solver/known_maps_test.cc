// Tests 3-5: surfaces with known conformal maps (Enneper's surface, a cylinder strip, planar
// meshes), pins, and the Riemann map's circle.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <map>
#include <set>

#include "test_meshes.h"
#include "unfold/parameterize.h"

namespace unfold {
namespace {

using cplx = std::complex<double>;

Parameterization run(const PolygonMesh& m, const std::string& preset, ParameterizeOptions* custom = nullptr) {
  ParameterizeOptions o;
  EXPECT_TRUE(apply_preset(preset, &o).ok());
  if (custom) {
    custom->weights = o.weights;  // caller sets pins etc. on top of the preset
    custom->boundary = o.boundary;
    custom->dual_point = o.dual_point;
    custom->boundary_dual = o.boundary_dual;
    o = *custom;
  }
  auto r = parameterize(m, o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? *r : Parameterization{};
}

std::vector<int> boundary_vertices(const PolygonMesh& m) {
  std::map<std::pair<int, int>, int> count;
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < m.face_size(f); ++k)
      count[{m.face_begin(f)[k], m.face_begin(f)[(k + 1) % m.face_size(f)]}]++;
  std::set<int> b;
  for (const auto& [e, n] : count)
    if (!count.count({e.second, e.first})) { b.insert(e.first); b.insert(e.second); }
  return {b.begin(), b.end()};
}

// The (x, y) of every vertex of a planar mesh: its identity layout.
std::vector<Vec2d> xy_of(const PolygonMesh& m) {
  std::vector<Vec2d> xy(m.num_vertices());
  for (std::size_t v = 0; v < xy.size(); ++v) xy[v] = {m.positions[v][0], m.positions[v][1]};
  return xy;
}

// Best similarity z ~ a w + c (complex least squares); returns the max residual.
double similarity_residual(const std::vector<Vec2d>& w, const std::vector<Vec2d>& z) {
  const int n = static_cast<int>(w.size());
  cplx mw = 0, mz = 0;
  for (int k = 0; k < n; ++k) { mw += cplx(w[k][0], w[k][1]); mz += cplx(z[k][0], z[k][1]); }
  mw /= double(n);
  mz /= double(n);
  cplx num = 0;
  double den = 0;
  for (int k = 0; k < n; ++k) {
    const cplx a = cplx(w[k][0], w[k][1]) - mw, b = cplx(z[k][0], z[k][1]) - mz;
    num += std::conj(a) * b;
    den += std::norm(a);
  }
  const cplx s = num / den;
  double worst = 0;
  for (int k = 0; k < n; ++k)
    worst = std::max(worst, std::abs(s * (cplx(w[k][0], w[k][1]) - mw) - (cplx(z[k][0], z[k][1]) - mz)) / std::abs(s));
  return worst;
}

// Test 3: the discrete Riemann map of Enneper's surface over a disc is the disc (u, v), up to
// a disc automorphism (here a rotation: the boundary is parameterized uniformly).
TEST(KnownMaps, RiemannMapOfEnnepersSurface) {
  const double R = 0.8;
  double previous_error = 0;
  for (int rings : {6, 12, 24}) {
    std::vector<Vec2d> params;
    PolygonMesh m = testing::polar_disc(rings, &params);
    testing::map_positions(&m, params, [&](double u, double v) { return testing::enneper(R * u, R * v); });
    const Parameterization p = run(m, "riemann");
    // The exact map's own (sampled) error on this mesh.
    const Metrics exact = compute_metrics(m, params);
    const double ours = p.metrics.angle_error_mean_rad;
    std::cout << "rings " << rings << ": faces " << m.num_faces() << ", angle error " << ours << " (exact map "
              << exact.angle_error_mean_rad << "), iterations " << p.summary.iterations << "\n";
    EXPECT_LE(ours, 1.10 * exact.angle_error_mean_rad) << "rings " << rings;
    if (previous_error > 0) {
      EXPECT_LE(ours, 0.55 * previous_error) << "at least linear convergence";
    }
    previous_error = ours;
    // Positions: the map agrees with (u, v) rotated so boundary vertex 0's image matches.
    const std::vector<int> b = boundary_vertices(m);
    double max_dev = 0;
    cplx rot = 0;
    for (int v : b) rot += cplx(p.uv[v][0], p.uv[v][1]) / cplx(params[v][0], params[v][1]);
    rot /= std::abs(rot);
    for (std::size_t v = 0; v < params.size(); ++v)
      max_dev = std::max(max_dev, std::abs(cplx(p.uv[v][0], p.uv[v][1]) - rot * cplx(params[v][0], params[v][1])));
    std::cout << "  max |z - rot * (u, v)| = " << max_dev << "\n";
    EXPECT_LT(max_dev, 0.2 / rings);
  }
}

// Test 5 (second half): the Riemann map puts the boundary on the unit circle.
TEST(KnownMaps, RiemannBoundaryOnTheUnitCircle) {
  std::vector<Vec2d> params;
  PolygonMesh m = testing::polar_disc(10, &params);
  testing::map_positions(&m, params, [](double u, double v) { return Vec3d{u, v, 0.4 * std::sin(2 * u) * v}; });
  const Parameterization p = run(m, "riemann");
  for (int v : boundary_vertices(m)) EXPECT_NEAR(std::hypot(p.uv[v][0], p.uv[v][1]), 1.0, 1e-3);
}

// Test 4: a developable cylinder strip unrolls isometrically with conformal_natural.
TEST(KnownMaps, CylinderStripUnrolls) {
  std::vector<Vec2d> params;
  const double r = 1.0, L = 0.75 * 2 * M_PI * r, W = 1.5;
  PolygonMesh m = testing::grid(48, 12, L, W, &params);
  testing::map_positions(&m, params, [&](double s, double t) { return Vec3d{r * std::cos(s / r), r * std::sin(s / r), t}; });
  const Parameterization p = run(m, "conformal_natural");
  std::cout << "cylinder: angle error " << p.metrics.angle_error_mean_rad << ", length ratio "
            << p.metrics.length_ratio_mean << "\n";
  EXPECT_LT(p.metrics.angle_error_mean_rad, 1e-3);
  EXPECT_GT(p.metrics.length_ratio_mean, 0.999);
  EXPECT_EQ(p.metrics.flipped_faces, 0);
}

// Test 4: a planar mesh maps to itself up to a similarity.
TEST(KnownMaps, PlanarMeshMapsToItself) {
  std::vector<Vec2d> params;
  PolygonMesh m = testing::polar_disc(8, &params);
  // An irregular planar disc: stretch and shear the polar disc in its plane.
  for (auto& p : m.positions) p = {1.3 * p[0] + 0.4 * p[1] + 0.1 * p[0] * p[0], 0.8 * p[1] - 0.05 * p[0] * p[1], 0};
  const std::vector<Vec2d> plane = xy_of(m);
  for (const char* preset : {"abf_like", "conformal_natural", "authalic", "lscm"}) {
    const Parameterization p = run(m, preset);
    EXPECT_LT(similarity_residual(plane, p.uv), 1e-6) << preset;
    EXPECT_LT(p.metrics.angle_error_mean_rad, 1e-6) << preset;
  }
}

// Test 5: pins end exactly where pinned (constrained texture mapping, Fig. 13-14).
TEST(KnownMaps, PinsEndWherePinned) {
  std::vector<Vec2d> params;
  PolygonMesh m = testing::polar_disc(8, &params);
  testing::map_positions(&m, params, [](double u, double v) { return Vec3d{u, v, 0.3 * u * v}; });
  for (const char* preset : {"abf_like", "conformal_natural", "authalic", "lscm", "riemann"}) {
    ParameterizeOptions o;
    const int nv = static_cast<int>(m.num_vertices());
    o.pins = {{0, {0.5, 0.5}}, {nv - 1, {1.7, 0.4}}, {nv / 2, {0.9, 1.1}}};
    if (std::string(preset) == "riemann") o.pins.pop_back();
    if (std::string(preset) == "riemann") o.pins = {{nv - 1, {1, 0}}, {nv - 1 - 3 * 8, {-1, 0}}};
    const Parameterization p = run(m, preset, &o);
    for (const Pin& pin : o.pins) {
      EXPECT_EQ(p.uv[pin.vertex][0], pin.uv[0]) << preset;
      EXPECT_EQ(p.uv[pin.vertex][1], pin.uv[1]) << preset;
    }
  }
}

// The paper's minimiser (L-BFGS) and its two-step circle start reach the same optimum as the
// default Levenberg-Marquardt from LSCM on a convex curved disc.
TEST(KnownMaps, LbfgsAndCircleStartAgreeWithGaussNewton) {
  std::vector<Vec2d> params;
  PolygonMesh m = testing::polar_disc(6, &params);
  testing::map_positions(&m, params, [](double u, double v) { return Vec3d{u, v, 0.3 * (u * u - 0.5 * v * v)}; });
  ParameterizeOptions o;
  ASSERT_TRUE(apply_preset("abf_like", &o).ok());
  o.solver.tolerance = 1e-12;
  o.solver.max_iterations = 5000;
  auto gn = parameterize(m, o);
  ASSERT_TRUE(gn.ok()) << gn.status().ToString();
  EXPECT_EQ(gn->summary.algorithm, "gauss_newton");
  ParameterizeOptions lb = o;
  lb.solver.algorithm = Algorithm::kLbfgs;
  auto l = parameterize(m, lb);
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  EXPECT_EQ(l->summary.algorithm, "lbfgs");
  EXPECT_NEAR(l->summary.final_energy.total, gn->summary.final_energy.total, 1e-4 * gn->summary.final_energy.total);
  ParameterizeOptions circle = o;
  circle.solver.initialization = Initialization::kCircle;
  auto c = parameterize(m, circle);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->summary.initialization, "circle");
  EXPECT_NEAR(c->summary.final_energy.total, gn->summary.final_energy.total, 1e-6 * gn->summary.final_energy.total);
  EXPECT_NEAR(c->metrics.angle_error_mean_rad, gn->metrics.angle_error_mean_rad, 1e-4);
}

// A strip around most of a bumpy torus: a large-residual minimum (A holds most of E there), where
// Gauss-Newton converges only linearly. The default solve hands over to full Newton steps and
// ends at the minimum that a solve to a far tighter tolerance reaches (within 0.1% of E): a
// step whose decrease the quadratic model overestimated does not count as convergence.
TEST(KnownMaps, LargeResidualStripReachesItsMinimum) {
  const double pi = 3.14159265358979323846;
  // 99 of the 100 ring steps, 10 of the 50 tube steps (the lower outer part of the tube),
  // every grid quad split along the same diagonal.
  const int nu = 99, nv = 10;
  PolygonMesh m;
  for (int j = 0; j <= nu; ++j)
    for (int i = 0; i <= nv; ++i) {
      const double u = 2 * pi * j / 100, v = 2 * pi * (i - nv) / 50;
      const double r = 0.35 + 0.02 * std::sin(10 * u) * std::cos(7 * v), c = 1 + r * std::cos(v);
      m.positions.push_back({c * std::cos(u), c * std::sin(u), r * std::sin(v)});
    }
  for (int j = 0; j < nu; ++j)
    for (int i = 0; i < nv; ++i) {
      const int a = j * (nv + 1) + i, b = a + 1, c = a + nv + 1, d = c + 1;
      m.add_face({a, c, d});
      m.add_face({a, d, b});
    }
  ParameterizeOptions o;
  ASSERT_TRUE(apply_preset("abf_like", &o).ok());
  auto fast = parameterize(m, o);
  ASSERT_TRUE(fast.ok()) << fast.status().ToString();
  ParameterizeOptions tight = o;
  tight.solver.tolerance = 1e-10;
  tight.solver.max_iterations = 2000;
  auto ref = parameterize(m, tight);
  ASSERT_TRUE(ref.ok()) << ref.status().ToString();
  const double e = fast->summary.final_energy.total, e_ref = ref->summary.final_energy.total;
  EXPECT_LE(e, e_ref * (1 + 1e-3)) << "stopped above the minimum: " << fast->summary.iterations << " iterations";
  bool newton = false;
  for (const std::string& n : fast->summary.notes) newton = newton || n.find("full Newton steps") != std::string::npos;
  EXPECT_TRUE(newton) << "no full Newton steps";
  EXPECT_EQ(fast->metrics.flipped_faces, 0);
}

// Enneper's surface over the square [-3, 3]^2: the default energy's minimum folds (the area term
// spreads the corners over each other), so the injectivity safeguard restarts from a Tutte
// embedding. Its descent with free boundary dual points alone stops at E 200.0, angle error
// 0.0925 (measured at ee5317c); the second descent, boundary dual points first tied to their
// edges' midpoints, reaches E 189.76, 0.0876, and is the one kept (issue 22: on camel_b E
// 95,093 -> 25,792). The bound sits between the two.
TEST(KnownMaps, SafeguardKeepsTheLowerDescentWithTiedBoundaryDuals) {
  std::vector<Vec2d> params;
  PolygonMesh m = testing::grid(20, 20, 6, 6, &params);
  testing::map_positions(&m, params, [](double u, double v) { return testing::enneper(u - 3, v - 3); });
  ParameterizeOptions o;
  ASSERT_TRUE(apply_preset("abf_like", &o).ok());
  auto r = parameterize(m, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->summary.initialization, "tutte_safeguard");
  bool tied = false;
  for (const std::string& n : r->summary.notes) tied = tied || n.find("first at their edges' midpoints") != std::string::npos;
  EXPECT_TRUE(tied) << "the tied descent was not kept";
  EXPECT_LT(r->summary.final_energy.total, 195.0);
  EXPECT_LT(r->metrics.angle_error_mean_rad, 0.09);
  EXPECT_EQ(r->metrics.flipped_faces, 0);
  EXPECT_EQ(r->metrics.overlapping_faces, 0);
}

// The Remark 6 per-triangle structure and native quads also map planar meshes to themselves.
TEST(KnownMaps, TriangleAndQuadStructuresOnPlanarMeshes) {
  std::vector<Vec2d> params;
  PolygonMesh tri = testing::polar_disc(5, &params);
  for (auto& p : tri.positions) p = {1.2 * p[0] + 0.3 * p[1], 0.9 * p[1], 0};
  const std::vector<Vec2d> plane = xy_of(tri);
  ParameterizeOptions o;
  o.structure = Structure::kTriangle;
  auto r = parameterize(tri, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->summary.structure, "triangle");
  EXPECT_LT(similarity_residual(plane, r->uv), 1e-6);

  PolygonMesh quads;
  const int n = 6;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) quads.positions.push_back({i + 0.2 * std::sin(0.7 * j), j + 0.15 * std::cos(0.9 * i), 0});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      quads.add_face({a, a + 1, a + n + 2, a + n + 1});
    }
  const std::vector<Vec2d> qplane = xy_of(quads);
  auto q = parameterize(quads, ParameterizeOptions{});
  ASSERT_TRUE(q.ok()) << q.status().ToString();
  EXPECT_EQ(q->summary.structure, "quad");
  EXPECT_LT(similarity_residual(qplane, q->uv), 1e-6);
  // Curved quads: a cylinder strip of quads unrolls with conformal_natural.
  for (auto& p : quads.positions) p = {std::cos(p[0] / 4), std::sin(p[0] / 4), p[1] / 4};
  ParameterizeOptions cn;
  ASSERT_TRUE(apply_preset("conformal_natural", &cn).ok());
  auto qc = parameterize(quads, cn);
  ASSERT_TRUE(qc.ok()) << qc.status().ToString();
  EXPECT_EQ(qc->metrics.flipped_faces, 0);
  EXPECT_LT(qc->metrics.angle_error_mean_rad, 0.02);
}

}  // namespace
}  // namespace unfold
