// Internal: the parts of the unwrapper (unwrap.cc) that the repack (repack.cc) uses as well: a
// primitive's triangle list, the free TEXCOORD slots and the material remapping of overwrite mode;
// mesh_asset.cc the stats without timings.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "model.h"

namespace unfold::gltf {

struct TrianglePrim {
  int index = 0;                  // primitive index in its mesh
  AccessorData positions;
  std::vector<uint32_t> corners;  // 3 per triangle, input vertex indices, no index repeated
};

// "triangles", "triangle_strip", ... for a primitive mode.
const char* mode_name(int mode);

// Triangle list of primitive p of mesh m (strips and fans expanded, triangles that repeat an
// index dropped) with its POSITION data.
Status collect(const tinygltf::Model& model, int m, int p, TrianglePrim* out);

// The smallest n (other than `skip`) with no TEXCOORD_n in `attributes`.
int first_free_texcoord(const std::map<std::string, int>& attributes, int skip);

// Overwrite mode: the materials of the primitives in `moved` ((mesh, primitive) -> the slot the
// old TEXCOORD_0 moved to) sample that slot where they sampled TEXCOORD_0 (a material shared with
// other primitives is cloned).
void apply_material_remaps(tinygltf::Model* model, const std::map<std::pair<int, int>, int>& moved);

// A copy of j without its "time_ms" objects, at any depth: the stats as the asset's extras keep
// them (the same input and options give the same bytes on every run).
nlohmann::json without_timings(const nlohmann::json& j);

// Bake (bake.cc), after apply_material_remaps: the textures that the primitives in `moved`
// sampled on their old TEXCOORD_0 re-sampled onto the new TEXCOORD_0, materials pointed at them,
// unused old textures / images / samplers dropped. Returns the "bake" stats object.
StatusOr<nlohmann::json> bake_textures(Asset::Impl* impl, const std::map<std::pair<int, int>, int>& moved,
                                       const UnwrapOptions& options);

}  // namespace unfold::gltf
