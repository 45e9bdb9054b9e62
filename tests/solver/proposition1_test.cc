// Test 2: Proposition 1 as an oracle (method.md §4). With circumcenter dual points,
// `harmonic` is the fixed-boundary cotan harmonic map and `lscm` is the free-boundary cotan
// conformal map (LSCM). The references below are computed independently: cotangents from the
// corner angles, a sparse LU solve, and LSCM as E_D(u) + E_D(v) - A(u, v) (Desbrun et al.).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>

#include "test_meshes.h"
#include "unfold/parameterize.h"

namespace unfold {
namespace {

using Vec3 = Eigen::Vector3d;

// A curved, non-obtuse patch: the equilateral hexagon lattice on a gentle saddle.
PolygonMesh curved_patch(int radius) {
  std::vector<Vec2d> p;
  PolygonMesh m = testing::hex_patch(radius, &p);
  testing::map_positions(&m, p, [](double u, double v) {
    return Vec3d{u, v, 0.12 * (u * u - v * v) + 0.05 * u * v};
  });
  return m;
}

Vec3 pos(const PolygonMesh& m, int v) {
  return {m.positions[v][0], m.positions[v][1], m.positions[v][2]};
}

double max_angle(const PolygonMesh& m) {
  double worst = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int* c = m.face_begin(f);
      const Vec3 a = pos(m, c[(k + 1) % 3]) - pos(m, c[k]),
                 b = pos(m, c[(k + 2) % 3]) - pos(m, c[k]);
      worst = std::max(worst, std::acos(a.dot(b) / (a.norm() * b.norm())));
    }
  return worst;
}

// Directed boundary edges i->j (surface on the left).
std::vector<std::pair<int, int>> boundary_edges(const PolygonMesh& m) {
  std::map<std::pair<int, int>, int> count;
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = m.face_begin(f)[k], b = m.face_begin(f)[(k + 1) % 3];
      count[{a, b}]++;
    }
  std::vector<std::pair<int, int>> out;
  for (const auto& [e, n] : count)
    if (!count.count({e.second, e.first})) out.push_back(e);
  return out;
}

// The boundary loop in order, surface on the left, from its smallest vertex index.
std::vector<int> boundary_loop(const PolygonMesh& m) {
  std::map<int, int> next;
  for (const auto& [i, j] : boundary_edges(m)) next[i] = j;
  std::vector<int> loop;
  if (next.empty()) return loop;
  int v = next.begin()->first;
  do {
    loop.push_back(v);
    v = next.at(v);
  } while (v != loop.front() && loop.size() <= next.size());
  return loop;
}

// |a - b| on the circle, in [0, pi].
double angle_gap(double a, double b) { return std::fabs(std::remainder(a - b, 2 * M_PI)); }

// Cotangent Laplacian weights w_ij = (cot a + cot b) / 2, from the corner angles.
std::map<std::pair<int, int>, double> cot_weights(const PolygonMesh& m) {
  std::map<std::pair<int, int>, double> w;
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int* c = m.face_begin(f);
      const int o = c[k], i = c[(k + 1) % 3], j = c[(k + 2) % 3];
      const Vec3 a = pos(m, i) - pos(m, o), b = pos(m, j) - pos(m, o);
      const double cot = a.dot(b) / a.cross(b).norm();
      w[{std::min(i, j), std::max(i, j)}] += 0.5 * cot;
    }
  return w;
}

double rel_diff(const std::vector<Vec2d>& a, const std::vector<Vec2d>& b) {
  double d = 0, lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (std::size_t v = 0; v < a.size(); ++v) {
    d = std::max(d, std::hypot(a[v][0] - b[v][0], a[v][1] - b[v][1]));
    for (int c = 0; c < 2; ++c) {
      lo[c] = std::min(lo[c], b[v][c]);
      hi[c] = std::max(hi[c], b[v][c]);
    }
  }
  return d / std::hypot(hi[0] - lo[0], hi[1] - lo[1]);
}

TEST(Proposition1, HarmonicPresetIsTheCotanHarmonicMap) {
  for (int radius : {4, 6}) {
    const PolygonMesh m = curved_patch(radius);
    ASSERT_LT(max_angle(m), M_PI / 2) << "the oracle needs a mesh without obtuse angles";
    ParameterizeOptions o;
    ASSERT_TRUE(apply_preset("harmonic", &o).ok());
    auto r = parameterize(m, o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->summary.termination, Termination::kLinearSolve);
    // Reference: the cotan Laplace equation with the same boundary values.
    const int n = static_cast<int>(m.num_vertices());
    std::vector<char> boundary(n, 0);
    for (const auto& [i, j] : boundary_edges(m)) boundary[i] = boundary[j] = 1;
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::VectorXd bu = Eigen::VectorXd::Zero(n), bv = Eigen::VectorXd::Zero(n);
    for (int v = 0; v < n; ++v)
      if (boundary[v]) {
        trip.emplace_back(v, v, 1.0);
        bu[v] = r->uv[v][0];
        bv[v] = r->uv[v][1];
      }
    for (const auto& [e, w] : cot_weights(m))
      for (auto [i, j] :
           {std::pair<int, int>{e.first, e.second}, std::pair<int, int>{e.second, e.first}})
        if (!boundary[i]) {
          trip.emplace_back(i, i, w);
          trip.emplace_back(i, j, -w);
        }
    Eigen::SparseMatrix<double> L(n, n);
    L.setFromTriplets(trip.begin(), trip.end());
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(L);
    ASSERT_EQ(lu.info(), Eigen::Success);
    const Eigen::VectorXd u = lu.solve(bu), v = lu.solve(bv);
    std::vector<Vec2d> ref(n);
    for (int k = 0; k < n; ++k) ref[k] = {u[k], v[k]};
    EXPECT_LT(rel_diff(r->uv, ref), 1e-8) << "radius " << radius;
    // The boundary is the unit circle by arc length: walking the loop with the surface on the
    // left from any vertex b_0, b_k sits at angle arg(b_0) + 2 pi s_k / length (counter-clockwise,
    // so no reflection), s_k the 3D arc length from b_0. The interior oracle above takes its
    // boundary from the solver, so only this pins the boundary down.
    const std::vector<int> loop = boundary_loop(m);
    ASSERT_EQ(static_cast<int>(loop.size()),
              static_cast<int>(std::count(boundary.begin(), boundary.end(), 1)));
    std::vector<double> s(loop.size() + 1, 0.0);
    for (std::size_t k = 0; k < loop.size(); ++k)
      s[k + 1] = s[k] + (pos(m, loop[(k + 1) % loop.size()]) - pos(m, loop[k])).norm();
    const double length = s.back();
    const double theta0 = std::atan2(r->uv[loop[0]][1], r->uv[loop[0]][0]);
    double worst = 0, spread = 0;  // spread: how far uniform spacing would be from arc length
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const int b = loop[k];
      EXPECT_NEAR(std::hypot(r->uv[b][0], r->uv[b][1]), 1.0, 1e-12) << "boundary vertex " << b;
      const double got = std::atan2(r->uv[b][1], r->uv[b][0]) - theta0;
      worst = std::max(worst, angle_gap(got, 2 * M_PI * s[k] / length));
      spread = std::max(spread, angle_gap(2 * M_PI * k / loop.size(), 2 * M_PI * s[k] / length));
    }
    std::cout << "harmonic boundary, radius " << radius << ": " << loop.size()
              << " vertices, worst angle gap " << worst << " rad (uniform spacing would be off by "
              << spread << ")\n";
    // Measured: 8.9e-16 at both radii; uniform spacing is off by 9.5e-3 (radius 4), 9.4e-3 (6).
    EXPECT_LT(worst, 1e-12) << "radius " << radius << ": boundary not placed by arc length";
    EXPECT_GT(spread, 1e-3)
        << "the patch's boundary edges must differ in length for this check to bite";
  }
}

// Independent LSCM: minimise E_D(u) + E_D(v) - A(u, v) with two pinned vertices.
std::vector<Vec2d> reference_lscm(const PolygonMesh& m, int a, Vec2d ua, int b, Vec2d ub) {
  const int n = static_cast<int>(m.num_vertices());
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2 * n, 2 * n);  // E = 1/2 x^T Q x, x = (u, v)
  for (const auto& [e, w] : cot_weights(m)) {
    // E_D(u) = 1/2 sum_e w_e (u_i - u_j)^2
    for (int c = 0; c < 2; ++c) {
      const int i = c * n + e.first, j = c * n + e.second;
      Q(i, i) += w;
      Q(j, j) += w;
      Q(i, j) -= w;
      Q(j, i) -= w;
    }
  }
  // A(u, v) = 1/2 sum over boundary edges i->j of (u_i v_j - u_j v_i).
  for (const auto& [i, j] : boundary_edges(m)) {
    Q(i, n + j) -= 0.5;
    Q(n + j, i) -= 0.5;
    Q(j, n + i) += 0.5;
    Q(n + i, j) += 0.5;
  }
  std::vector<int> free;
  for (int k = 0; k < 2 * n; ++k)
    if (k % n != a && k % n != b) free.push_back(k);
  Eigen::VectorXd fixed = Eigen::VectorXd::Zero(2 * n);
  fixed[a] = ua[0];
  fixed[n + a] = ua[1];
  fixed[b] = ub[0];
  fixed[n + b] = ub[1];
  const Eigen::VectorXd rhs_full = -Q * fixed;
  Eigen::MatrixXd Qf(free.size(), free.size());
  Eigen::VectorXd rhs(free.size());
  for (std::size_t r = 0; r < free.size(); ++r) {
    rhs[r] = rhs_full[free[r]];
    for (std::size_t c = 0; c < free.size(); ++c) Qf(r, c) = Q(free[r], free[c]);
  }
  const Eigen::VectorXd x = Qf.ldlt().solve(rhs);
  Eigen::VectorXd all = fixed;
  for (std::size_t r = 0; r < free.size(); ++r) all[free[r]] = x[r];
  std::vector<Vec2d> out(n);
  for (int k = 0; k < n; ++k) out[k] = {all[k], all[n + k]};
  return out;
}

// The lscm preset with its two pins at the ends of the first boundary edge of m, the edge laid
// along u at its 3D length (the square case of Proposition 1: H is 0 exactly).
struct EdgePinnedLscm {
  int a = 0, b = 0;
  double length = 0;
  StatusOr<Parameterization> result;
};
EdgePinnedLscm lscm_pinned_at_a_boundary_edge(const PolygonMesh& m) {
  const auto [a, b] = boundary_edges(m).front();
  const double length = (pos(m, b) - pos(m, a)).norm();
  ParameterizeOptions o;
  EXPECT_TRUE(apply_preset("lscm", &o).ok());
  o.pins = {{a, {0, 0}}, {b, {length, 0}}};
  return {a, b, length, parameterize(m, o)};
}

TEST(Proposition1, LscmPresetIsLscmWhenPinsAreTheEndsOfOneBoundaryEdge) {
  const PolygonMesh m = curved_patch(6);
  ASSERT_LT(max_angle(m), M_PI / 2);
  const auto [a, b, length, r] = lscm_pinned_at_a_boundary_edge(m);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const auto ref = reference_lscm(m, a, {0, 0}, b, {length, 0});
  EXPECT_LT(rel_diff(r->uv, ref), 1e-8);
  EXPECT_LT(r->summary.final_energy.conformal, 1e-20);  // the square case: H = 0 exactly
}

TEST(Proposition1, LscmPresetIsCloseToLscmWithPinsFarApart) {
  const PolygonMesh m = curved_patch(6);
  // Two boundary vertices far apart.
  int a = 0, b = 0;
  double best = -1;
  const auto edges = boundary_edges(m);
  for (const auto& [i, unused_i] : edges)
    for (const auto& [j, unused_j] : edges) {
      const double dd = (pos(m, i) - pos(m, j)).norm();
      if (dd > best) {
        best = dd;
        a = i;
        b = j;
      }
    }
  ParameterizeOptions o;
  ASSERT_TRUE(apply_preset("lscm", &o).ok());
  o.pins = {{a, {0, 0}}, {b, {best, 0}}};
  auto r = parameterize(m, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const auto ref = reference_lscm(m, a, {0, 0}, b, {best, 0});
  const double diff = rel_diff(r->uv, ref);
  std::cout << "lscm preset vs LSCM, pins far apart: relative difference " << diff << ", H "
            << r->summary.final_energy.conformal << "\n";
  // The primal telescoped system at the free vertices is LSCM's normal equations, so the primal
  // positions are exactly LSCM's (better than the 1e-3 of a least-squares solve over all quads);
  // the quad system is over-determined by one complex equation, so H keeps a residual there.
  EXPECT_LT(diff, 1e-8);
  EXPECT_GT(r->summary.final_energy.conformal, 1e-12);
}

// From 50000 dual points on they are solved by CHOLMOD's supernodal Cholesky (telescoped.cc),
// not Eigen's simplicial LDL^T: the square case must still integrate them exactly (H = 0: a
// wrong dual solve leaves H > 0). No dense reference_lscm here (25k vertices); skipped with
// UNFOLD_SMALL_TESTS=1 (sanitizers).
TEST(Proposition1, LscmPresetOnADiscOfMoreThan50kFacesKeepsHZero) {
  const char* small = std::getenv("UNFOLD_SMALL_TESTS");
  if (small != nullptr && small[0] == '1') GTEST_SKIP() << "UNFOLD_SMALL_TESTS=1: a 50k-face disc";
  const PolygonMesh m = curved_patch(92);  // 6 r^2 = 50784 triangles
  ASSERT_GT(m.num_faces(), 50000u);
  const StatusOr<Parameterization> r = lscm_pinned_at_a_boundary_edge(m).result;
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->summary.algorithm, "telescoped");
  std::cout << "lscm preset, " << m.num_faces() << " faces, pins at one boundary edge: H "
            << r->summary.final_energy.conformal << "\n";
  // Measured 2.3e-21 on 8k faces (rounding); with the pins far apart H is above 1e-12.
  EXPECT_LT(r->summary.final_energy.conformal, 1e-16);
  EXPECT_EQ(r->metrics.flipped_faces, 0);
}

}  // namespace
}  // namespace unfold
