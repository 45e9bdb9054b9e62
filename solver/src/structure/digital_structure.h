// Stage "structure" for digital surfaces (paper §2.3, method.md §7): the native quad structure
// of the surfels, with rho of each surfel's projection on the plane of its smoothed normal, and
// the metric terms (A, L, L', B) and normalisers on that projected geometry (method.md §5 note).
#pragma once

#include <vector>

#include "structure/conformal_structure.h"
#include "mesh/disc_mesh.h"

namespace unfold::internal {

// `face_normals[f]`: the estimated unit normal of working face f (an all-quad DiscMesh);
// `min_cos`: DigitalOptions::min_tangent_cos, resolved (tangent_plane.h).
StatusOr<ConformalStructure> build_digital_structure(const DiscMesh& mesh,
                                                     const std::vector<Eigen::Vector3d>& face_normals,
                                                     double min_cos);

}  // namespace unfold::internal
