// The dual points of the telescoped solve (telescoped.cc, method.md §4) are H's least-squares
// dual points for the primal layout: checked here independently of how they are computed, by
// H's gradient with respect to every free dual point (zero at the minimum of a convex quadratic)
// on the lscm preset's two square cases: pins at the ends of one boundary edge (H = 0) and pins
// far apart (H > 0: the dual points come from integrating the residual plus a potential).
#include "minimize/telescoped.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "disc/disc_problem.h"
#include "energy/problem.h"
#include "mesh/disc_mesh.h"
#include "structure/conformal_structure.h"
#include "test_meshes.h"

namespace unfold {
namespace {

PolygonMesh curved_patch(int radius) {
  std::vector<Vec2d> p;
  PolygonMesh m = testing::hex_patch(radius, &p);
  testing::map_positions(&m, p, [](double u, double v) {
    return Vec3d{u, v, 0.12 * (u * u - v * v) + 0.05 * u * v};
  });
  return m;
}

struct Solved {
  double h = 0;                // H at the solution
  double dual_gradient = 0;    // largest |dH/d(dual coordinate)|
  double primal_gradient = 0;  // largest |dH/d(primal coordinate)| (not zero where H > 0)
};

// The lscm preset's set-up (H alone, circumcenters, every boundary-edge dual point tied to its
// edge's midpoint) with boundary vertices boundary[0] and boundary[k] fixed.
Solved solve_pinned(const PolygonMesh& m, int k) {
  Solved out;
  auto dm = internal::build_disc_mesh(m, internal::FaceMode::kTriangles);
  EXPECT_TRUE(dm.ok());
  auto cs = internal::build_conformal_structure(*dm, internal::StructureKind::kDual,
                                                DualPoint::kCircumcenter);
  EXPECT_TRUE(cs.ok());
  const int a = dm->boundary[0], b = dm->boundary[k];
  internal::CoordinateSetup setup(cs->num_unknowns());
  setup.fix(a, {0, 0});
  setup.fix(b, {(dm->X[a] - dm->X[b]).norm(), 0});
  const int first = cs->num_primal + cs->num_face_duals;
  const bool neighbours = k == 1;
  for (int e = 0; e < cs->num_edge_duals; ++e) {
    const auto& ends = cs->edge_dual_ends[e];
    // Pins at the ends of one edge: its dual point stays free (Proposition 1 (iii)).
    if (neighbours && ((ends[0] == a && ends[1] == b) || (ends[0] == b && ends[1] == a))) continue;
    setup.tie_to_midpoint(first + e, ends[0], ends[1]);
  }
  internal::LeastSquaresProblem p;
  EnergyWeights h_only{1, 0, 0, 0, 0, 0};
  internal::add_energy_blocks(
      *cs, h_only, [&](int u) { return setup.is_fixed(u); }, &p);
  setup.apply(std::vector<internal::cplx>(cs->num_unknowns(), 0.0), &p);
  EXPECT_TRUE(internal::is_square_conformal_system(*dm, *cs, p));
  auto z = internal::solve_square_conformal_system(*dm, *cs, p);
  EXPECT_TRUE(z.ok()) << z.status().ToString();
  if (!z.ok()) return out;
  Eigen::VectorXd grad;
  out.h = internal::energy_and_gradient(p, *z, &grad);
  for (int u = 0; u < cs->num_unknowns(); ++u)
    for (int c = 0; c < 2; ++c) {
      const internal::CoordMap& cm = p.coords[2 * u + c];
      if (p.unknown_kind[u] != internal::LeastSquaresProblem::UnknownKind::kFree)
        continue;  // fixed, tied
      double& worst = u < cs->num_primal ? out.primal_gradient : out.dual_gradient;
      worst = std::max(worst, std::abs(grad[cm.dof[0]]));
    }
  return out;
}

TEST(TelescopedDuals, PinsAtOneBoundaryEdgeGiveHZero) {
  const Solved s = solve_pinned(curved_patch(8), 1);
  std::cout << "pins at one edge: H " << s.h << ", dual gradient " << s.dual_gradient << "\n";
  EXPECT_LT(s.h, 1e-20);
  EXPECT_LT(s.dual_gradient, 1e-10);
}

TEST(TelescopedDuals, PinsFarApartGiveTheLeastSquaresDualPoints) {
  const PolygonMesh m = curved_patch(8);
  auto dm = internal::build_disc_mesh(m, internal::FaceMode::kTriangles);
  ASSERT_TRUE(dm.ok());
  const int k = static_cast<int>(dm->boundary.size()) / 2;
  const Solved s = solve_pinned(m, k);
  std::cout << "pins far apart: H " << s.h << ", dual gradient " << s.dual_gradient
            << ", primal gradient " << s.primal_gradient << "\n";
  // H > 0 (the pins' stars are over-determined); the dual points still minimise it: the
  // gradient at the duals is rounding against the primal one, which is not minimised.
  EXPECT_GT(s.h, 1e-12);
  EXPECT_GT(s.primal_gradient, 1e-8);
  EXPECT_LT(s.dual_gradient, 1e-6 * s.primal_gradient);
}

// parameterize() releases the problem's coordinate map before the telescoped solve and hands it
// the start layout instead (its fixed unknowns hold their values): the solution must be the same,
// bit for bit, as the one read from the map.
TEST(TelescopedDuals, FixedValuesFromTheLayoutGiveTheSameSolution) {
  const PolygonMesh m = curved_patch(8);
  auto dm = internal::build_disc_mesh(m, internal::FaceMode::kTriangles);
  ASSERT_TRUE(dm.ok());
  auto cs = internal::build_conformal_structure(*dm, internal::StructureKind::kDual,
                                                DualPoint::kCircumcenter);
  ASSERT_TRUE(cs.ok());
  const int a = dm->boundary[0], b = dm->boundary[dm->boundary.size() / 2];
  internal::CoordinateSetup setup(cs->num_unknowns());
  setup.fix(a, {0.3, -0.2});
  setup.fix(b, {0.3 + (dm->X[a] - dm->X[b]).norm(), 0.1});
  const int first = cs->num_primal + cs->num_face_duals;
  for (int e = 0; e < cs->num_edge_duals; ++e)
    setup.tie_to_midpoint(first + e, cs->edge_dual_ends[e][0], cs->edge_dual_ends[e][1]);
  internal::LeastSquaresProblem p;
  EnergyWeights h_only{1, 0, 0, 0, 0, 0};
  internal::add_energy_blocks(
      *cs, h_only, [&](int u) { return setup.is_fixed(u); }, &p);
  // A start layout that is not the solution: every free coordinate at 0.25.
  const Eigen::VectorXd x =
      setup.apply(std::vector<internal::cplx>(cs->num_unknowns(), {0.25, 0.25}), &p);
  ASSERT_TRUE(internal::is_square_conformal_system(*dm, *cs, p));
  auto from_map = internal::solve_square_conformal_system(*dm, *cs, p);
  ASSERT_TRUE(from_map.ok()) << from_map.status().ToString();
  std::vector<internal::cplx> layout;
  p.to_z(x, &layout);
  std::vector<internal::CoordMap>().swap(p.coords);  // as parameterize() does
  auto from_layout = internal::solve_square_conformal_system(*dm, *cs, p, &layout);
  ASSERT_TRUE(from_layout.ok()) << from_layout.status().ToString();
  ASSERT_EQ(from_layout->size(), from_map->size());
  for (std::size_t u = 0; u < from_map->size(); ++u)
    ASSERT_EQ((*from_layout)[u], (*from_map)[u]) << "unknown " << u;
  EXPECT_EQ((*from_layout)[a], internal::cplx(0.3, -0.2));
  // A layout of the wrong size is an error, not a read past its end.
  layout.pop_back();
  EXPECT_FALSE(internal::solve_square_conformal_system(*dm, *cs, p, &layout).ok());
}

}  // namespace
}  // namespace unfold
