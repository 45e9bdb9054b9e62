// The neutral scene message: how the decoder child (unfold-decode) hands a Scene to its parent
// over a pipe. A versioned little-endian binary format of our own, read by a parser that must be
// safe on arbitrary bytes (a decoder that a malformed file took over writes what it likes):
//
//   header  "UNFSCENE" (8 bytes), u32 version (1), u32 flags (bit 0: the child's network was
//           isolated), u32 counts: materials, meshes, nodes, notes; the Dropped counts (8 x u32)
//   material  str name, f32[4] base colour, then per slot (5): u8 kind (0 none, 1 embedded,
//             2 external), u32 uv_set, kind 1: str mime, blob bytes; kind 2: str file
//   mesh      str name, i32 material, u32 vertices, u32 triangles, u32 uv sets, u8 flags (bit 0
//             normals, bit 1 colours), then f32 positions[3V], normals[3V]?, colours[4V]?,
//             per set f32[2V], u32 indices[3T]
//   node      str name, i32 parent, f32[16] matrix, u32 mesh count, u32 meshes[]
//   note      str
//   trailer   "ENDSCENE"
// where str and blob are u32 length + bytes. Nothing follows the trailer.
//
// Decoding checks every count against the bytes that remain before it allocates, every index
// against what it indexes, every float for finiteness, the parent links for cycles, and the
// totals against SceneLimits: it allocates at most a small multiple of the message's size.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "unfold/scene/scene.h"
#include "unfold/status.h"

namespace unfold::scene {

constexpr uint32_t kSceneMessageVersion = 1;
constexpr uint32_t kSceneFlagNetworkIsolated = 1;

struct SceneLimits {
  std::size_t max_message_bytes = std::size_t{1} << 30;  // the whole message
  std::size_t max_triangles = 20'000'000;                // summed over the meshes
  std::size_t max_vertices = 20'000'000;                 // summed over the meshes
  uint32_t max_meshes = 65'536;
  uint32_t max_nodes = 1'000'000;
  uint32_t max_materials = 65'536;
  uint32_t max_uv_sets = 8;          // per mesh (assimp has at most 8)
  uint32_t max_string_bytes = 4096;  // names, media types, file names, notes
  uint32_t max_notes = 64;
};

// The message for `scene` (flags as above). Sizes beyond u32 are the caller's to avoid (the
// decoder child checks SceneLimits before it writes).
std::string encode_scene_message(const Scene& scene, uint32_t flags = 0);

// Parses and validates a message. kInvalidMesh naming the first defect ("mesh 3: index 4021 of
// triangle 17 is not below the 300 vertices"). `flags` (optional) receives the header's flags.
StatusOr<Scene> decode_scene_message(std::string_view bytes, const SceneLimits& limits = {},
                                     uint32_t* flags = nullptr);

// Checks a Scene built in memory the way decode_scene_message checks a parsed one (indices,
// finite values, acyclic parents, limits), e.g. before encoding it.
Status validate_scene(const Scene& scene, const SceneLimits& limits = {});

}  // namespace unfold::scene
