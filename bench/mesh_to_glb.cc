// mesh_to_glb IN.obj|.off|.ply OUT.glb: the mesh's positions (as 32-bit floats) and its faces
// (fanned into triangles) as a GLB of one triangle-list primitive, nothing else. The bench
// (bench/atlas_vs_xatlas.sh) runs both atlases on this file, so that xatlas, which reads
// glTF only, and ours see the same triangles.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "unfold/io/mesh_io.h"

namespace {

void append(std::string* out, const void* data, std::size_t n) { out->append(static_cast<const char*>(data), n); }

void append_u32(std::string* out, std::uint32_t v) { append(out, &v, 4); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: mesh_to_glb IN.obj|.off|.ply OUT.glb\n");
    return 2;
  }
  unfold::StatusOr<unfold::io::MeshFile> file = unfold::io::read_mesh_file(argv[1]);
  if (!file.ok()) {
    std::fprintf(stderr, "mesh_to_glb: %s\n", file.status().ToString().c_str());
    return 3;
  }
  const unfold::PolygonMesh& mesh = file->mesh;
  std::string bin;
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (const auto& p : mesh.positions)
    for (int d = 0; d < 3; ++d) {
      const float x = static_cast<float>(p[d]);
      append(&bin, &x, 4);
      lo[d] = std::min(lo[d], x), hi[d] = std::max(hi[d], x);
    }
  const std::size_t position_bytes = bin.size();
  std::size_t triangles = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* v = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k, ++triangles)
      for (int c : {v[0], v[k], v[k + 1]}) append_u32(&bin, static_cast<std::uint32_t>(c));
  }
  char json[2048];
  std::snprintf(json, sizeof json,
                "{\"asset\":{\"version\":\"2.0\",\"generator\":\"unfold bench/mesh_to_glb\"},\"scene\":0,"
                "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":4}]}],"
                "\"buffers\":[{\"byteLength\":%zu}],"
                "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":%zu,\"target\":34962},"
                "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34963}],"
                "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":%zu,\"type\":\"VEC3\","
                "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g]},"
                "{\"bufferView\":1,\"componentType\":5125,\"count\":%zu,\"type\":\"SCALAR\"}]}",
                bin.size(), position_bytes, position_bytes, bin.size() - position_bytes, mesh.positions.size(), lo[0],
                lo[1], lo[2], hi[0], hi[1], hi[2], 3 * triangles);
  std::string text = json;
  while (text.size() % 4) text += ' ';  // chunks are 4-byte aligned (JSON padded with spaces)
  std::string glb;
  append_u32(&glb, 0x46546C67);  // "glTF"
  append_u32(&glb, 2);
  append_u32(&glb, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
  append_u32(&glb, static_cast<std::uint32_t>(text.size()));
  append_u32(&glb, 0x4E4F534A);  // "JSON"
  glb += text;
  append_u32(&glb, static_cast<std::uint32_t>(bin.size()));
  append_u32(&glb, 0x004E4942);  // "BIN"
  glb += bin;
  std::ofstream out(argv[2], std::ios::binary);
  out.write(glb.data(), static_cast<std::streamsize>(glb.size()));
  return out.good() ? 0 : 4;
}
