// The two-level preconditioner of the default preset's Gauss-Newton steps
// (solver/src/minimize/two_level_preconditioner.h): on the default preset's own problem (dual
// structure, centroid dual points, free boundary, E = 100 H + A at its LSCM start), conjugate
// gradients preconditioned by it must solve the complex preconditioner's system M x = b to the
// same solution as the whole system's Cholesky factorisation, in a bounded number of steps, and
// the preconditioner must be Hermitian positive definite (CG's requirement).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "disc/disc_problem.h"
#include "disc/start_layout.h"
#include "energy/problem.h"
#include "mesh/disc_mesh.h"
#include "minimize/complex_preconditioner.h"
#include "structure/conformal_structure.h"
#include "test_meshes.h"
#include "unfold/parameterize.h"

namespace unfold {
namespace {

using internal::cplx;

// A curved grid disc (a bumpy height field), about 2 * n^2 triangles.
PolygonMesh bumpy_grid(int n) {
  std::vector<Vec2d> params;
  PolygonMesh m = testing::grid(n, n, 1.0, 1.0, &params);
  testing::map_positions(&m, params, [](double u, double v) {
    return Vec3d{u, v, 0.15 * std::sin(5 * u) * std::cos(4 * v) + 0.1 * u * u};
  });
  return m;
}

struct DefaultProblem {
  PolygonMesh input;
  ParameterizeOptions options;
  internal::DiscMesh mesh;
  internal::ConformalStructure cs;
  internal::LeastSquaresProblem problem;
  std::vector<cplx> z;
};

// The default preset's problem at its start, built by the stages parameterize() runs.
void build_default_problem(int n, DefaultProblem* d) {
  d->input = bumpy_grid(n);
  ASSERT_TRUE(apply_preset("abf_like", &d->options).ok());
  auto mesh_or = internal::build_disc_mesh(d->input, internal::FaceMode::kTriangles);
  ASSERT_TRUE(mesh_or.ok()) << mesh_or.status().message();
  d->mesh = *mesh_or;
  auto cs_or = internal::build_conformal_structure(d->mesh, internal::StructureKind::kDual,
                                                   d->options.dual_point);
  ASSERT_TRUE(cs_or.ok());
  d->cs = *cs_or;
  auto setup_or = internal::make_disc_setup(d->input, d->options, d->mesh, d->cs,
                                            internal::StructureKind::kDual, false);
  ASSERT_TRUE(setup_or.ok()) << setup_or.status().message();
  internal::DiscSetup& setup = *setup_or;
  internal::add_boundary_facts(&setup);
  std::string start;
  auto uv_or = internal::start_layout(setup, &start);
  ASSERT_TRUE(uv_or.ok());
  auto x_or = internal::build_disc_problem(setup, *uv_or, &d->problem);
  ASSERT_TRUE(x_or.ok());
  d->problem.to_z(*x_or, &d->z);
}

// Complex CG on M x = b (M Hermitian, its upper triangle) preconditioned by `precondition`,
// from zero to the relative residual tol; returns the steps taken (max_it + 1: not converged).
template <typename P>
int pcg(const Eigen::SparseMatrix<cplx>& upper, const Eigen::VectorXcd& b, const P& precondition,
        double tol, int max_it, Eigen::VectorXcd* x_out) {
  const Eigen::SparseMatrix<cplx> m = upper.selfadjointView<Eigen::Upper>();
  Eigen::VectorXcd x = Eigen::VectorXcd::Zero(b.size()), r = b, z = precondition(r), p = z;
  cplx rz = r.dot(z);
  for (int k = 0; k < max_it; ++k) {
    const Eigen::VectorXcd mp = m * p;
    const cplx a = rz / p.dot(mp);
    x += a * p;
    r -= a * mp;
    if (r.norm() <= tol * b.norm()) {
      *x_out = x;
      return k + 1;
    }
    z = precondition(r);
    const cplx rz_new = r.dot(z);
    p = z + (rz_new / rz) * p;
    rz = rz_new;
  }
  *x_out = x;
  return max_it + 1;
}

TEST(TwoLevel, SolvesTheWholeSystemsStepInFewCgSteps) {
  DefaultProblem d;
  // 3,200 faces: large enough for CHOLMOD's supernodal factorisation of the whole system (on a
  // 24 x 24 grid its simplicial LL^H reported the positive definite M as not positive definite).
  build_default_problem(40, &d);
  const internal::LeastSquaresProblem& p = d.problem;
  ASSERT_FALSE(p.dual_prediction.empty()) << "the dual structure predicts its dual points";
  // Gauss-Newton and Newton models, lightly damped as Levenberg-Marquardt starts (lambda 1e-6
  // on the diagonal) and heavily damped as the flip barrier's steps are.
  for (const bool newton : {false, true})
    for (const double lambda : {1e-6, 1.0}) {
      internal::ComplexPreconditioner full(p, false), two(p, true);
      ASSERT_FALSE(full.two_level());
      ASSERT_TRUE(two.two_level());
      Eigen::VectorXd grad, diag;
      two.assemble_real(d.z, newton, &grad, &diag);
      ASSERT_TRUE(full.factorize(d.z, lambda, diag, newton));
      ASSERT_TRUE(two.factorize(d.z, lambda, diag, newton));
      // The same matrix M for both (the two-level one factorises only its coarse part).
      const Eigen::SparseMatrix<cplx> diff = full.matrix() - two.matrix();
      ASSERT_EQ(diff.norm(), 0.0);
      const Eigen::SparseMatrix<cplx>& upper = full.matrix();
      const int n = static_cast<int>(upper.rows());
      ASSERT_GT(n, 3 * static_cast<int>(d.mesh.num_vertices()) - 10)
          << "vertices, face and boundary dual points";

      std::mt19937 rng(11);
      std::normal_distribution<double> normal;
      Eigen::VectorXcd b(n), u(n), v(n);
      const auto& real_of = two.real_of();
      for (int k = 0; k < n; ++k) {
        // The Gauss-Newton step's right-hand side: the gradient on the complex variables.
        b[k] = cplx(real_of[k][0] >= 0 ? grad[real_of[k][0]] : 0.0,
                    real_of[k][1] >= 0 ? grad[real_of[k][1]] : 0.0);
        u[k] = cplx(normal(rng), normal(rng));
        v[k] = cplx(normal(rng), normal(rng));
      }
      // Hermitian: <u, P v> = <P u, v>; positive definite: <u, P u> > 0.
      const Eigen::VectorXcd pu = two.solve_complex(u), pv = two.solve_complex(v);
      EXPECT_NEAR(std::abs(u.dot(pv) - pu.dot(v)), 0.0, 1e-9 * std::abs(u.dot(pv)));
      EXPECT_GT(u.dot(pu).real(), 0.0);

      const Eigen::VectorXcd exact = full.solve_complex(b);
      const Eigen::SparseMatrix<cplx> m = upper.selfadjointView<Eigen::Upper>();
      ASSERT_LE((m * exact - b).norm(), 1e-8 * b.norm());
      Eigen::VectorXcd x;
      const int steps = pcg(
          upper, b, [&](const Eigen::VectorXcd& r) { return two.solve_complex(r); }, 1e-8, 300, &x);
      Eigen::VectorXcd x_plain;
      const int plain = pcg(
          upper, b, [](const Eigen::VectorXcd& r) { return r; }, 1e-8, 600, &x_plain);
      std::printf("newton %d lambda %g: two-level %d CG steps, unpreconditioned %d\n", newton,
                  lambda, steps, plain);
      // Measured to 1e-8: 69 steps at lambda 1e-6 (unpreconditioned: over 600), 18 at lambda 1
      // (35), where the damping makes M diagonally dominant. The default preset's solves stop at
      // 1e-1-1e-4 of the real model: 2-14 steps on the shared discs.
      EXPECT_LE(steps, lambda < 1e-3 ? 100 : 40) << "newton " << newton << " lambda " << lambda;
      EXPECT_GT(plain, lambda < 1e-3 ? 4 * steps : steps) << "the preconditioner helps";
      EXPECT_LE((x - exact).norm(), 1e-6 * exact.norm())
          << "newton " << newton << " lambda " << lambda;
    }
}

}  // namespace
}  // namespace unfold
