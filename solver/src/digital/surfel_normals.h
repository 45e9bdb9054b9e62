// The surfel normals the digital structure uses for a mesh, from DigitalOptions: shared by
// parameterize (one layout) and parameterize_atlas (which grows and judges charts by them).
#pragma once

#include <string>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold::internal {

// One unit normal per face of `mesh`: options.face_normals (one per face of `mesh`), else
// options.object_normals matched by surfel, else estimate_surfel_normals with
// options.normal_steps (auto: default_normal_steps of the face count). kInvalidArgument when
// given normals do not match the mesh. *note (optional) says which source was used.
StatusOr<std::vector<Vec3d>> resolve_surfel_normals(const PolygonMesh& mesh, const DigitalOptions& options,
                                                    std::string* note = nullptr);

}  // namespace unfold::internal
