#include "unfold/io/atlas_io.h"

#include <algorithm>
#include <utility>
#include <vector>

namespace unfold::io {
namespace {

// `source` with the reversed faces reversed, and the matching corner UVs.
MeshFile oriented(const MeshFile& source, const Atlas& atlas, std::vector<int>* corner_uv) {
  MeshFile out = source;
  *corner_uv = atlas.corner_uv;
  if (corner_uv->size() != out.mesh.face_indices.size()) return out;  // the writer says so
  const bool normals = out.obj.corner_normals.size() == out.mesh.face_indices.size();
  for (std::size_t f = 0; f < out.mesh.num_faces() && f < atlas.face_reversed.size(); ++f) {
    if (!atlas.face_reversed[f]) continue;
    const int b = out.mesh.face_offsets[f], e = out.mesh.face_offsets[f + 1];
    std::reverse(out.mesh.face_indices.begin() + b, out.mesh.face_indices.begin() + e);
    std::reverse(corner_uv->begin() + b, corner_uv->begin() + e);
    if (normals) std::reverse(out.obj.corner_normals.begin() + b, out.obj.corner_normals.begin() + e);
  }
  return out;
}

}  // namespace

StatusOr<std::string> encode_mesh_atlas(const MeshFile& source, const Atlas& atlas,
                                        MeshFormat format) {
  std::vector<int> corner_uv;
  const MeshFile file = oriented(source, atlas, &corner_uv);
  return encode_mesh_wedges(file, atlas.uv, atlas.uv_vertex, corner_uv, format);
}

Status write_mesh_file_atlas(const MeshFile& source, const Atlas& atlas, const std::string& path) {
  std::vector<int> corner_uv;
  const MeshFile file = oriented(source, atlas, &corner_uv);
  return write_mesh_file_wedges(file, atlas.uv, atlas.uv_vertex, corner_uv, path);
}

}  // namespace unfold::io
