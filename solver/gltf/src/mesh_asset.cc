// A mesh with one UV per vertex as an Asset (gltf_asset.h, mesh_asset): what the CLI and the
// server write when an OBJ / OFF / PLY input is asked for glTF, through the same writer (and the
// same checks of the written UVs) as an unwrapped glTF asset.
#include <algorithm>
#include <cstring>
#include <limits>

#include "model.h"
#include "unwrap_parts.h"

namespace unfold::gltf {

StatusOr<Asset> mesh_asset(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                           const nlohmann::json& stats, bool fit) {
  const std::size_t n = mesh.num_vertices();
  if (uv.size() != n) {
    return InvalidArgument("mesh_asset: " + std::to_string(uv.size()) + " UVs for " +
                           std::to_string(n) + " vertices");
  }
  if (mesh.num_faces() == 0) return InvalidArgument("mesh_asset: the mesh has no face");
  if (n > std::size_t{std::numeric_limits<uint32_t>::max()}) {
    return InvalidArgument("mesh_asset: too many vertices for 32-bit indices");
  }

  double lo[2] = {0, 0}, scale = 1;
  if (fit) {
    double hi[2];
    lo[0] = lo[1] = std::numeric_limits<double>::max();
    hi[0] = hi[1] = std::numeric_limits<double>::lowest();
    for (const Vec2d& t : uv)
      for (int c = 0; c < 2; ++c) lo[c] = std::min(lo[c], t[c]), hi[c] = std::max(hi[c], t[c]);
    const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
    scale = extent > 0 ? 1.0 / extent : 1.0;
  }

  auto impl = std::make_unique<Asset::Impl>();
  tinygltf::Model& model = impl->model;
  model.asset.version = "2.0";
  model.asset.generator = "unfold";

  AccessorData positions = make_accessor_data(n, 3, TINYGLTF_COMPONENT_TYPE_FLOAT);
  AccessorData texcoords = make_accessor_data(n, 2, TINYGLTF_COMPONENT_TYPE_FLOAT);
  for (std::size_t v = 0; v < n; ++v) {
    const float p[3] = {static_cast<float>(mesh.positions[v][0]),
                        static_cast<float>(mesh.positions[v][1]),
                        static_cast<float>(mesh.positions[v][2])};
    const float t[2] = {static_cast<float>((uv[v][0] - lo[0]) * scale),
                        static_cast<float>(1.0 - (uv[v][1] - lo[1]) * scale)};
    std::memcpy(positions.bytes.data() + v * 12, p, 12);
    std::memcpy(texcoords.bytes.data() + v * 8, t, 8);
  }
  std::vector<uint32_t> corners;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const int* c = mesh.face_begin(f);
    for (int k = 1; k + 1 < mesh.face_size(f); ++k)
      for (int v : {c[0], c[k], c[k + 1]}) corners.push_back(static_cast<uint32_t>(v));
  }
  AccessorData indices =
      make_accessor_data(corners.size(), 1, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  std::memcpy(indices.bytes.data(), corners.data(), indices.bytes.size());

  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = add_accessor(&model, positions, TINYGLTF_TYPE_VEC3, true, true);
  prim.attributes["TEXCOORD_0"] = add_accessor(&model, texcoords, TINYGLTF_TYPE_VEC2, true, true);
  prim.indices = add_accessor(&model, indices, TINYGLTF_TYPE_SCALAR, false, false);
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh gmesh;
  gmesh.primitives.push_back(std::move(prim));
  model.meshes.push_back(std::move(gmesh));
  tinygltf::Node node;
  node.mesh = 0;
  model.nodes.push_back(std::move(node));
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(std::move(scene));
  model.defaultScene = 0;

  impl->mesh_accessor.assign(model.accessors.size(), true);
  const nlohmann::json extras = {
      {"method", "generalized discrete conformal map (Cartade et al. 2013)"},
      {"stats", without_timings(stats)},
      {"primitives", nlohmann::json::array({{{"primitive", 0},
                                             {"mode", "triangles"},
                                             {"status", "parameterized"},
                                             {"texcoord", 0}}})}};
  impl->mesh_extras.push_back(
      extras.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  return Asset(std::move(impl));
}

}  // namespace unfold::gltf
