// Exact H = 0 solutions through the primal-only telescoped system (method.md §4, the step behind
// paper eq. 7). Summing the quad equations around a primal vertex i cancels the face dual points:
//   sum_j rho_ij (z_j - z_i) = m_{p i} - m_{i n}
// (the boundary-edge dual points before and after i; zero for interior vertices). Where the
// quad system is square (§3) this primal system has the size of a cotan Laplacian, and the dual
// points follow by integrating c_f - c_g = rho_e (z_j - z_i) across the dual graph.
#pragma once

#include <Eigen/SparseCore>
#include <vector>

#include "energy/problem.h"
#include "structure/conformal_structure.h"

namespace unfold::internal {

// Solves M x = rhs for a Hermitian positive definite M given by its upper triangle (Eigen's
// simplicial LL^H below 8000 unknowns, CHOLMOD's supernodal one above). False when the
// factorisation fails or the solution is not finite; callers check the residual they need.
bool solve_hermitian_system(const Eigen::SparseMatrix<cplx>& upper, const Eigen::VectorXcd& rhs,
                            Eigen::VectorXcd* x);

// True when `problem` (dual structure, H only) has a square primal telescoped system:
// (ii) every primal boundary vertex and one boundary-edge dual point fixed, or (iii) two boundary
// vertices fixed and every boundary-edge dual point at the midpoint of its edge (the one joining
// the two fixed vertices, if they are neighbours, may be free). Proposition 1: with
// circumcenters these are the cotan harmonic map and exactly LSCM.
bool is_square_conformal_system(const DiscMesh& mesh, const ConformalStructure& cs, const LeastSquaresProblem& problem);

// Solves that system for the primal vertices, then the dual points by least squares on H with
// the primal vertices fixed (integrated along the dual graph, with a potential's gradient where
// the pins leave a residual: telescoped.cc); returns every unknown, or an error when singular.
// The fixed unknowns' values come from problem.coords, or from `layout` when given (a layout of
// the problem, e.g. to_z's of the start, whose fixed unknowns hold their values): then coords
// may be released before the solve (parameterize.cc, at 1M faces 120 MB).
StatusOr<std::vector<cplx>> solve_square_conformal_system(
    const DiscMesh& mesh, const ConformalStructure& cs, const LeastSquaresProblem& problem,
    const std::vector<cplx>* layout = nullptr);

}  // namespace unfold::internal
