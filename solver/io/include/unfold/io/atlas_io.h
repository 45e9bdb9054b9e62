// An atlas (unfold/atlas.h) with its mesh file: the wedge writers of mesh_io.h with the faces the
// atlas's repair reversed written reversed (their corners, corner UVs and OBJ corner normals), so
// that every chart's UVs run counter-clockwise. Shared by the CLI and the server.
#pragma once

#include <string>

#include "unfold/atlas.h"
#include "unfold/io/mesh_io.h"
#include "unfold/status.h"

namespace unfold::io {

// encode_mesh_wedges() of atlas.uv / uv_vertex / corner_uv, faces oriented as above.
StatusOr<std::string> encode_mesh_atlas(const MeshFile& source, const Atlas& atlas,
                                        MeshFormat format);
// Same, format from the extension of `path` (.obj / .ply), written to `path`.
Status write_mesh_file_atlas(const MeshFile& source, const Atlas& atlas, const std::string& path);

}  // namespace unfold::io
