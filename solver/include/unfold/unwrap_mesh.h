// One polygon mesh, disc or not, to UVs: the path the CLI (OBJ / OFF / PLY input) and the server
// share. A disc keeps the disc path (parameterize(): one UV per vertex); a mesh that is not one
// (kNotADisc, or kInvalidMesh for input the atlas's repair may fix) becomes an atlas of disc
// charts (parameterize_atlas(): wedge UVs, one per chart corner). A disc whose layout still
// folds (flipped or overlapping faces) or collapses (5% of its triangles stretched more than
// 1000:1, or 1% of them too small for 32-bit texture coordinates) although the options ask for an injective free-boundary layout (prevent_flips, no
// pins) becomes the atlas too, when the atlas does better; its summary's first note says so. The glTF unwrapper takes the same path for each mesh.
// No HTTP, JSON or threads in here.
#pragma once

#include <optional>

#include "unfold/atlas.h"
#include "unfold/mesh.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold {

struct MeshUnwrap {
  std::optional<Parameterization> disc;  // the mesh is a disc: uv[i] belongs to vertex i
  std::optional<Atlas> atlas;            // else this
};

// Errors: parameterize()'s (options, a disc that fails), else the atlas's; when the mesh was
// invalid for parameterize() and the atlas fails too, parameterize()'s reason (kCancelled
// always wins). kSolverFailed when the result holds non-finite or too few UVs.
StatusOr<MeshUnwrap> unwrap_mesh(const PolygonMesh& mesh, const ParameterizeOptions& options,
                                 const AtlasOptions& atlas_options,
                                 const ProgressCallback& progress = {});

}  // namespace unfold
