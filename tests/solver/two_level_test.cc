// The two-level preconditioner of the default preset's Gauss-Newton steps
// (solver/src/minimize/two_level_preconditioner.h): on the default preset's own problem (dual
// structure, centroid dual points, free boundary, E = 100 H + A at its LSCM start), conjugate
// gradients preconditioned by it must solve the complex preconditioner's system M x = b to the
// same solution as the whole system's Cholesky factorisation, in a bounded number of steps, and
// the preconditioner must be Hermitian positive definite (CG's requirement).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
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

// The coarse matrix as TwoLevelPreconditioner built it before issue 21, kept as the reference:
// S = Q^T (M Q) by Eigen's sparse products, its upper triangle, then (sparsify) every entry off
// the kept pairs rerouted through the common neighbours of its ends (w = -Re > 0) or else put
// onto both diagonals by its modulus, summed by setFromTriplets.
Eigen::SparseMatrix<cplx> reference_coarse_matrix(const Eigen::SparseMatrix<cplx>& upper,
                                                  const internal::TwoLevelPreconditioner& tl,
                                                  bool sparsify) {
  using CSpMat = Eigen::SparseMatrix<cplx>;
  const CSpMat m = upper.selfadjointView<Eigen::Upper>();
  const CSpMat q = tl.coarse_space().cast<cplx>();
  const CSpMat qt = q.transpose();
  const CSpMat mq = m * q;
  const CSpMat full = qt * mq;
  CSpMat s = full.triangularView<Eigen::Upper>();
  s.makeCompressed();
  if (!sparsify) return s;
  const auto& keep = tl.kept_pairs();
  const int n = static_cast<int>(s.rows());
  std::vector<std::vector<int>> adj(n);
  for (const auto& [i, j] : keep) {
    adj[i].push_back(j);
    adj[j].push_back(i);
  }
  for (auto& a : adj) std::sort(a.begin(), a.end());
  std::vector<Eigen::Triplet<cplx>> t;
  std::vector<double> extra(n, 0.0);
  for (int j = 0; j < s.outerSize(); ++j)
    for (CSpMat::InnerIterator it(s, j); it; ++it) {
      const int i = static_cast<int>(it.row());
      if (i == j || std::binary_search(keep.begin(), keep.end(), std::make_pair(i, j))) {
        t.emplace_back(i, j, it.value());
        continue;
      }
      cplx rest = it.value();
      const double w = -rest.real();
      std::vector<int> common;
      std::set_intersection(adj[i].begin(), adj[i].end(), adj[j].begin(), adj[j].end(),
                            std::back_inserter(common));
      if (w > 0 && !common.empty()) {
        rest = cplx(0, rest.imag());
        extra[i] -= w;
        extra[j] -= w;
        const double wc = 2 * w / static_cast<double>(common.size());
        for (int c : common) {
          extra[i] += wc;
          extra[j] += wc;
          extra[c] += 2 * wc;
          t.emplace_back(std::min(i, c), std::max(i, c), -wc);
          t.emplace_back(std::min(j, c), std::max(j, c), -wc);
        }
      }
      extra[i] += std::abs(rest);
      extra[j] += std::abs(rest);
    }
  for (int k = 0; k < n; ++k) t.emplace_back(k, k, extra[k]);
  CSpMat sp(n, n);
  sp.setFromTriplets(t.begin(), t.end());
  return sp;
}

// |a - b| / |b| in the Frobenius norm, and the largest entry of |a - b| against b's largest.
void expect_same_matrix(const Eigen::SparseMatrix<cplx>& a, const Eigen::SparseMatrix<cplx>& b,
                        const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  const Eigen::SparseMatrix<cplx> d = a - b;
  double dmax = 0, bmax = 0;
  for (int j = 0; j < d.outerSize(); ++j)
    for (Eigen::SparseMatrix<cplx>::InnerIterator it(d, j); it; ++it)
      dmax = std::max(dmax, std::abs(it.value()));
  for (int j = 0; j < b.outerSize(); ++j)
    for (Eigen::SparseMatrix<cplx>::InnerIterator it(b, j); it; ++it)
      bmax = std::max(bmax, std::abs(it.value()));
  ASSERT_GT(b.norm(), 0.0) << what;
  std::printf("%s: |S - S_ref| / |S_ref| %.2e, max entry %.2e of %.2e\n", what, d.norm() / b.norm(),
              dmax, bmax);
  EXPECT_LE(d.norm(), 1e-12 * b.norm()) << what;
  EXPECT_LE(dmax, 1e-12 * bmax) << what;
}

// The coarse matrix computed on the patterns fixed at the first factorisation (issue 21) equals
// the sparse-product construction, on two different z and both models (so the numeric-only path
// runs again on one plan), with and without the rerouting onto the kept pattern.
TEST(TwoLevel, CoarseMatrixEqualsTheSparseProductConstruction) {
  DefaultProblem d;
  build_default_problem(30, &d);  // 1,800 faces: fast under sanitizers too
  const internal::LeastSquaresProblem& p = d.problem;
  internal::ComplexPreconditioner two(p, true);
  ASSERT_TRUE(two.two_level());
  const internal::TwoLevelPreconditioner& tl = *two.two_level_preconditioner();
  // The same coarse space without the rerouting, factorising the same matrices.
  internal::TwoLevelPreconditioner::Options raw_options;
  raw_options.sparsify = false;
  internal::TwoLevelPreconditioner raw(Eigen::SparseMatrix<double>(tl.coarse_space()),
                                       tl.dual(), tl.kept_pairs(), raw_options);
  // A second point: the start moved by a few per cent of its spread, so that every value of M
  // changes while its pattern does not.
  std::vector<cplx> z2 = d.z;
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  double spread = 0;
  for (const cplx& v : d.z) spread = std::max(spread, std::abs(v - d.z[0]));
  for (cplx& v : z2) v += 0.02 * spread * cplx(normal(rng), normal(rng));
  Eigen::Index s_nnz = -1;
  for (const auto& [z, newton] : {std::pair{&d.z, false}, std::pair{&z2, true}, std::pair{&z2, false}}) {
    Eigen::VectorXd grad, diag;
    two.assemble_real(*z, newton, &grad, &diag);
    ASSERT_TRUE(two.factorize(*z, 1e-6, diag, newton));
    const Eigen::SparseMatrix<cplx>& upper = two.matrix();
    // M's both triangles as the sweeps read them (upper's columns and rows): exactly the
    // self-adjoint view's.
    const Eigen::SparseMatrix<cplx> m = upper.selfadjointView<Eigen::Upper>();
    ASSERT_EQ(tl.full_matrix().nonZeros(), m.nonZeros());
    EXPECT_EQ(Eigen::SparseMatrix<cplx>(tl.full_matrix() - m).norm(), 0.0);
    const Eigen::SparseMatrix<cplx> ref = reference_coarse_matrix(upper, tl, true);
    const Eigen::SparseMatrix<cplx> ref_raw = reference_coarse_matrix(upper, tl, false);
    ASSERT_GT(ref_raw.nonZeros(), ref.nonZeros()) << "entries off the kept pairs to reroute";
    expect_same_matrix(tl.coarse_matrix(), ref, "sparsified");
    // One pattern for every call (the plan's).
    if (s_nnz >= 0) {
      EXPECT_EQ(tl.coarse_matrix().nonZeros(), s_nnz);
    }
    s_nnz = tl.coarse_matrix().nonZeros();
    raw.factorize(upper);
    expect_same_matrix(raw.coarse_matrix(), ref_raw, "raw");
  }
}

}  // namespace
}  // namespace unfold
