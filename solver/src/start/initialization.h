// Starting layouts for the minimiser (method.md §4.1, §9): the paper's circle, the free-boundary
// cotan LSCM (Lévy et al. 2002), and a Tutte embedding with mean-value weights (Floater 2003),
// which never flips a triangle. All return one UV per primal (compact) vertex.
#pragma once

#include <complex>
#include <utility>
#include <vector>

#include "mesh/disc_mesh.h"
#include "unfold/status.h"

namespace unfold::internal {

using cplx = std::complex<double>;

// Boundary vertices placed on a circle of radius `radius` by arc length, starting at angle 0.
std::vector<cplx> circle_boundary(const DiscMesh& mesh, double radius);

// Two boundary vertices far apart in 3D (positions in mesh.boundary).
std::pair<int, int> far_boundary_pair(const DiscMesh& mesh);

// Free-boundary LSCM with vertices a -> 0 and b -> |X_a - X_b|.
StatusOr<std::vector<cplx>> lscm_layout(const DiscMesh& mesh, int a, int b);

// Tutte embedding (mean-value weights) with the boundary on the circle `boundary`.
StatusOr<std::vector<cplx>> tutte_layout(const DiscMesh& mesh, const std::vector<cplx>& boundary);


}  // namespace unfold::internal
