// Test 1: finite-difference checks of every energy term's gradient and Jacobian, and of the
// normal equations the Gauss-Newton solver assembles, on small random meshes of every structure.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <random>

#include <Eigen/CholmodSupport>

#include "structure/conformal_structure.h"
#include "mesh/disc_mesh.h"
#include "energy/problem.h"
#include "minimize/complex_preconditioner.h"
#include "minimize/flip_barrier.h"
#include "minimize/minimize.h"
#include "minimize/normal_equations.h"
#include "test_meshes.h"

namespace unfold {
namespace {

using internal::cplx;

PolygonMesh bumpy_disc(unsigned seed) {
  std::vector<Vec2d> params;
  PolygonMesh m = testing::polar_disc(3, &params);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.03, 0.03);
  testing::map_positions(&m, params, [&](double u, double v) {
    return Vec3d{u + jitter(rng), v + jitter(rng), 0.3 * std::sin(2 * u) * std::cos(3 * v)};
  });
  return m;
}

PolygonMesh bumpy_quads() {
  PolygonMesh m;
  const int n = 4;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.push_back({i + 0.1 * std::sin(j), j + 0.1 * std::cos(i), 0.2 * std::sin(i + 2.0 * j)});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      m.add_face({a, a + 1, a + n + 2, a + n + 1});
    }
  return m;
}

struct Case {
  const char* name;
  internal::StructureKind kind;
  DualPoint dual;
};

// Problem with every coordinate free, except one fixed unknown and (dual structure) every
// boundary-edge dual point tied to its edge's midpoint, so the tied path is checked too.
internal::LeastSquaresProblem make_problem(const internal::ConformalStructure& cs, const EnergyWeights& w) {
  internal::LeastSquaresProblem p;
  internal::add_energy_blocks(cs, w, [](int u) { return u == 0; }, &p);
  p.coords.assign(2 * cs.num_unknowns(), internal::CoordMap{});
  const int first_edge_dual = cs.num_primal + cs.num_face_duals;
  for (int u = 0; u < cs.num_unknowns(); ++u)
    for (int d = 0; d < 2; ++d) {
      auto& c = p.coords[2 * u + d];
      if (u == 0) {
        c.constant = 0.25 * (d + 1);
      } else if (u < first_edge_dual) {
        c.n = 1;
        c.dof[0] = 2 * (u - 1) + d;
        c.w[0] = 1;
      }
    }
  p.num_dofs = 2 * (first_edge_dual - 1);
  for (int k = 0; k < cs.num_edge_duals; ++k)
    for (int d = 0; d < 2; ++d) {
      auto& c = p.coords[2 * (first_edge_dual + k) + d];
      c = internal::CoordMap{};
      for (int e : cs.edge_dual_ends[k]) {
        const auto& src = p.coords[2 * e + d];
        c.constant += 0.5 * src.constant;
        for (int t = 0; t < src.n; ++t) {
          c.dof[c.n] = src.dof[t];
          c.w[c.n++] = 0.5 * src.w[t];
        }
      }
    }
  return p;
}

void check_term(const PolygonMesh& mesh, const Case& c, int term) {
  SCOPED_TRACE(std::string(c.name) + " term " + std::to_string(term));
  auto dm = internal::build_disc_mesh(mesh, c.kind == internal::StructureKind::kQuad ? internal::FaceMode::kQuads
                                                                                     : internal::FaceMode::kTriangles);
  ASSERT_TRUE(dm.ok()) << dm.status().ToString();
  auto cs = internal::build_conformal_structure(*dm, c.kind, c.dual);
  ASSERT_TRUE(cs.ok());
  EnergyWeights w{0, 0, 0, 0, 0, 0};
  double* weight[] = {&w.conformal, &w.circle, &w.boundary_length, &w.edge_length, &w.area, &w.boundary_angle};
  if (term < internal::kTermBarrier) *weight[term] = 1.3;
  internal::LeastSquaresProblem p = make_problem(*cs, w);
  std::mt19937 rng(7 + term);
  std::uniform_real_distribution<double> uni(-1, 1);
  Eigen::VectorXd x(p.num_dofs);
  std::vector<cplx> z;
  if (term == internal::kTermBarrier) {
    // The barrier needs positively oriented triangles: start from the planar projection.
    for (int u = 1; u < cs->num_primal + cs->num_face_duals; ++u)
      for (int d = 0; d < 2; ++d) x[2 * (u - 1) + d] = cs->position3d[u][d] + 0.01 * uni(rng);
    p.scale[internal::kTermBarrier] = 0.7;
    for (int f = 0; f < dm->num_faces(); ++f) {
      internal::Block b;
      b.type = internal::BlockType::kBarrier;
      b.term = internal::kTermBarrier;
      b.nz = 3;
      b.var = {dm->corner(f, 0), dm->corner(f, 1), dm->corner(f, 2), 0};
      b.target = 0.02 + 0.01 * f;
      p.blocks.push_back(b);
    }
    p.coords[0].constant = cs->position3d[0][0];
    p.coords[1].constant = cs->position3d[0][1];
  } else {
    for (int k = 0; k < p.num_dofs; ++k) x[k] = uni(rng);
  }
  ASSERT_FALSE(p.blocks.empty());
  p.to_z(x, &z);
  Eigen::VectorXd grad, res;
  Eigen::SparseMatrix<double> J;
  const double e = internal::energy_and_gradient(p, z, &grad);
  internal::residuals_and_jacobian(p, z, &res, &J);
  EXPECT_NEAR(res.squaredNorm(), e, 1e-10 * (1 + e));
  EXPECT_NEAR(p.total_energy(z), e, 1e-10 * (1 + e));
  // Gradient and Jacobian columns against central differences.
  const double h = 1e-6;
  const Eigen::MatrixXd Jd = Eigen::MatrixXd(J);
  double worst_g = 0, worst_j = 0;
  for (int k = 0; k < p.num_dofs; ++k) {
    Eigen::VectorXd xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    std::vector<cplx> zp, zm;
    p.to_z(xp, &zp);
    p.to_z(xm, &zm);
    const double fd = (p.total_energy(zp) - p.total_energy(zm)) / (2 * h);
    worst_g = std::max(worst_g, std::abs(fd - grad[k]) / (1 + std::abs(grad[k])));
    Eigen::VectorXd rp, rm;
    Eigen::SparseMatrix<double> unused;
    internal::residuals_and_jacobian(p, zp, &rp, &unused);
    internal::residuals_and_jacobian(p, zm, &rm, &unused);
    const Eigen::VectorXd col = (rp - rm) / (2 * h);
    worst_j = std::max(worst_j, (col - Jd.col(k)).lpNorm<Eigen::Infinity>() / (1 + Jd.col(k).lpNorm<Eigen::Infinity>()));
  }
  EXPECT_LT(worst_g, 1e-5);
  EXPECT_LT(worst_j, 1e-5);
  // The assembled normal equations equal J^T J and J^T r.
  Eigen::SparseMatrix<double> jtj;
  Eigen::VectorXd g;
  internal::normal_equations(p, z, &jtj, &g);
  const Eigen::MatrixXd full = Jd.transpose() * Jd;
  const Eigen::MatrixXd upper = Eigen::MatrixXd(jtj).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd expected_upper = full.triangularView<Eigen::Upper>();
  EXPECT_LT((upper - expected_upper).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + full.lpNorm<Eigen::Infinity>()));
  EXPECT_LT((g - Jd.transpose() * res).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + g.lpNorm<Eigen::Infinity>()));
  EXPECT_LT((2 * g - grad).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + grad.lpNorm<Eigen::Infinity>()));

  // Full Newton: half the exact Hessian of E, against central differences of the gradient (the
  // barrier is not a polynomial: its Newton matrix is its Gauss-Newton one).
  Eigen::SparseMatrix<double> hn;
  Eigen::VectorXd gn;
  internal::newton_equations(p, z, &hn, &gn);
  EXPECT_LT((gn - g).lpNorm<Eigen::Infinity>(), 1e-12 * (1 + g.lpNorm<Eigen::Infinity>()));
  const Eigen::MatrixXd hn_upper = Eigen::MatrixXd(hn).triangularView<Eigen::Upper>();
  Eigen::MatrixXd half_hessian(p.num_dofs, p.num_dofs);
  for (int k = 0; k < p.num_dofs; ++k) {
    Eigen::VectorXd xp = x, xm = x, gp, gm;
    xp[k] += h;
    xm[k] -= h;
    std::vector<cplx> zp, zm;
    p.to_z(xp, &zp);
    p.to_z(xm, &zm);
    internal::energy_and_gradient(p, zp, &gp);
    internal::energy_and_gradient(p, zm, &gm);
    half_hessian.col(k) = (gp - gm) / (4 * h);
  }
  const Eigen::MatrixXd expected_newton =
      term == internal::kTermBarrier ? expected_upper : Eigen::MatrixXd(half_hessian.triangularView<Eigen::Upper>());
  EXPECT_LT((hn_upper - expected_newton).lpNorm<Eigen::Infinity>(), 1e-5 * (1 + expected_newton.lpNorm<Eigen::Infinity>()))
      << "Newton matrix of term " << term;
  if (term != internal::kTermBarrier && term != internal::kTermConformal && term != internal::kTermBoundaryAngle) {
    EXPECT_GT((hn_upper - expected_upper).lpNorm<Eigen::Infinity>(), 1e-6 * (1 + full.lpNorm<Eigen::Infinity>()))
        << "a quadratic residual with a second-order term of zero";
  }

  // The complex preconditioner's Hermitian matrix is the rotation-invariant part of the real
  // quadratic form: dz^H M dz = (q(dz) + q(i dz)) / 2, for Gauss-Newton and Newton alike.
  std::mt19937 dz_rng(7);
  std::normal_distribution<double> normal;
  for (bool newton : {false, true}) {
    std::vector<std::array<int, 2>> real_of;
    const Eigen::MatrixXcd M = internal::complex_normal_matrix(p, z, newton, &real_of);
    const Eigen::MatrixXd R_upper = newton ? hn_upper : upper;
    const Eigen::MatrixXd R = R_upper + R_upper.transpose() - Eigen::MatrixXd(R_upper.diagonal().asDiagonal());
    for (int trial = 0; trial < 3; ++trial) {
      Eigen::VectorXcd dz(M.rows());
      Eigen::VectorXd dx = Eigen::VectorXd::Zero(p.num_dofs), dx_i = dx;
      for (int k = 0; k < dz.size(); ++k) {
        dz[k] = cplx(normal(dz_rng), normal(dz_rng));
        const cplx iz = cplx(0, 1) * dz[k];
        if (real_of[k][0] >= 0) dx[real_of[k][0]] = dz[k].real(), dx_i[real_of[k][0]] = iz.real();
        if (real_of[k][1] >= 0) dx[real_of[k][1]] = dz[k].imag(), dx_i[real_of[k][1]] = iz.imag();
      }
      const double hermitian = (dz.adjoint() * M * dz)(0).real();
      const double averaged = 0.5 * (dx.dot(R * dx) + dx_i.dot(R * dx_i));
      EXPECT_NEAR(hermitian, averaged, 1e-9 * (1 + std::abs(averaged))) << "term " << term << " newton " << newton;
    }
  }

  // The real model on the complex preconditioner's pattern, which CG multiplies by while that
  // preconditioner serves, is the assembled one: E, gradient, diagonal and every product.
  for (bool newton : {false, true}) {
    Eigen::VectorXd gb, db;
    Eigen::MatrixXd dense;
    const double eb = internal::complex_pattern_model(p, z, newton, &gb, &db, &dense);
    const Eigen::MatrixXd R_upper = newton ? hn_upper : upper;
    const Eigen::MatrixXd R = R_upper + R_upper.transpose() - Eigen::MatrixXd(R_upper.diagonal().asDiagonal());
    const double scale = 1 + R.lpNorm<Eigen::Infinity>();
    EXPECT_NEAR(eb, e, 1e-10 * (1 + e)) << "newton " << newton;
    EXPECT_LT((gb - g).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + g.lpNorm<Eigen::Infinity>())) << "newton " << newton;
    EXPECT_LT((db - R.diagonal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale) << "newton " << newton;
    EXPECT_LT((dense - R).lpNorm<Eigen::Infinity>(), 1e-9 * scale) << "newton " << newton;
  }
}

TEST(EnergyGradient, EveryTermEveryStructure) {
  const Case cases[] = {
      {"dual centroid", internal::StructureKind::kDual, DualPoint::kCentroid},
      {"dual circumcenter", internal::StructureKind::kDual, DualPoint::kCircumcenter},
      {"dual incenter", internal::StructureKind::kDual, DualPoint::kIncenter},
      {"triangle (Remark 6)", internal::StructureKind::kTriangle, DualPoint::kCentroid},
      {"quad", internal::StructureKind::kQuad, DualPoint::kCentroid},
  };
  for (const Case& c : cases) {
    const PolygonMesh mesh = c.kind == internal::StructureKind::kQuad ? bumpy_quads() : bumpy_disc(3);
    for (int term = 0; term < internal::kNumTerms; ++term) check_term(mesh, c, term);
  }
}

// The conformal residuals vanish for the identity map of a planar mesh (every structure),
// which pins down the sign and orientation conventions of rho.
TEST(EnergyGradient, PlanarIdentityHasZeroConformalEnergy) {
  std::vector<Vec2d> params;
  PolygonMesh flat = testing::polar_disc(4, &params);
  for (auto kind : {internal::StructureKind::kDual, internal::StructureKind::kTriangle}) {
    for (auto dual : {DualPoint::kCentroid, DualPoint::kCircumcenter, DualPoint::kIncenter}) {
      auto dm = internal::build_disc_mesh(flat, internal::FaceMode::kTriangles);
      ASSERT_TRUE(dm.ok());
      auto cs = internal::build_conformal_structure(*dm, kind, dual);
      ASSERT_TRUE(cs.ok());
      // A mirror image is not conformal: the residual of conj(z) does not vanish. For a quad
      // (c_f - c_g) - rho (v_j - v_i) it is 2 Im(rho) |v_j - v_i| = twice the quad's width
      // across its edge (for a triangle, twice its height), so it is bounded away from 0 on this
      // well-shaped disc; a residual that vanishes identically (all coefficients 0, or its
      // variables collapsed onto one) would pass the identity check above but not this.
      double mirror_min = 1e300;
      for (const auto& r : cs->conformal) {
        cplx s = 0, mirror = 0;
        for (int k = 0; k < r.n; ++k) {
          const cplx z(cs->position3d[r.var[k]][0], cs->position3d[r.var[k]][1]);
          s += r.coef[k] * z;
          mirror += r.coef[k] * std::conj(z);
        }
        ASSERT_LT(std::abs(s), 1e-12);
        mirror_min = std::min(mirror_min, std::abs(mirror));
      }
      ASSERT_FALSE(cs->conformal.empty());
      // Measured on polar_disc(4): 0.38 (triangle), 0.10-0.16 (dual, by dual point).
      EXPECT_GT(mirror_min, 0.05) << "the conformal residual does not see a reflection (kind "
                                  << static_cast<int>(kind) << ", dual point " << static_cast<int>(dual) << ")";
      std::cout << "planar identity, kind " << static_cast<int>(kind) << " dual " << static_cast<int>(dual)
                << ": smallest mirror-image residual " << mirror_min << "\n";
    }
  }
}

// The solver's CHOLMOD settings (simplicial factors on small systems) must still report an
// indefinite matrix: the full Newton steps fall back to Gauss-Newton on that report. A small
// Newton-like matrix, J^T J of a path graph plus a negative second-order term on one entry.
TEST(EnergyGradient, CholmodReportsIndefinite) {
  const int n = 40;
  auto matrix = [&](double shift) {
    std::vector<Eigen::Triplet<double>> t;
    for (int i = 0; i < n; ++i) {
      t.emplace_back(i, i, i + 1 < n ? 2.0 : 1.0);
      if (i + 1 < n) t.emplace_back(i, i + 1, -1.0);
    }
    t.emplace_back(n / 2, n / 2, shift);
    Eigen::SparseMatrix<double> m(n, n);
    m.setFromTriplets(t.begin(), t.end());
    return m;
  };
  for (double shift : {1.0, -3.0}) {
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Upper> llt;
    internal::configure_cholmod(&llt.cholmod());
    const Eigen::SparseMatrix<double> m = matrix(shift);
    llt.compute(m);
    if (shift < 0) {
      EXPECT_NE(llt.info(), Eigen::Success) << "an indefinite matrix was factorised";
      continue;
    }
    ASSERT_EQ(llt.info(), Eigen::Success);
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1, 2);
    const Eigen::VectorXd x = llt.solve(b);
    EXPECT_LT((m.selfadjointView<Eigen::Upper>() * x - b).norm(), 1e-10 * b.norm());
  }
}

}  // namespace
}  // namespace unfold
