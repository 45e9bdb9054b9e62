// The neutral scene: what a third-party importer (assimp, in the unfold-decode child process)
// hands back to Unfold, and what solver/gltf turns into a glTF asset. Plain data, no assimp: the
// parent side (this library) never links the importer.
//
// Conventions are glTF's: node matrices column-major, local to the parent; positions, normals in
// the mesh's own frame; UVs with v measured from the top (as assimp gives them after
// aiProcess_FlipUVs; glTF wants the same); colours linear RGBA in [0,1]; triangles only.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace unfold::scene {

// The texture slots a glTF metallic-roughness material has.
enum class TextureSlot { kBaseColor, kNormal, kEmissive, kMetallicRoughness, kOcclusion };
constexpr int kTextureSlots = 5;
const char* TextureSlotName(TextureSlot slot);  // "base_color", ...

// A texture reference: embedded image bytes (with their media type) or an external file name as
// the input names it (resolved by whoever has a file system: the CLI, never the server).
struct Texture {
  std::string mime;     // "image/png", "image/jpeg", or "" when unknown / external
  std::string bytes;    // embedded image, encoded (PNG, JPEG, ...); empty when external
  std::string file;     // external file name; empty when embedded
  uint32_t uv_set = 0;  // which of the mesh's UV sets it samples
  bool present() const { return !bytes.empty() || !file.empty(); }
};

struct Material {
  std::string name;
  std::array<float, 4> base_color = {1, 1, 1, 1};  // RGBA factor, each in [0,1]
  std::array<Texture, kTextureSlots> textures;     // by TextureSlot
};

struct Mesh {
  std::string name;
  std::vector<float> positions;             // 3 per vertex
  std::vector<float> normals;               // 3 per vertex, or empty
  std::vector<float> colors;                // 4 per vertex (RGBA), or empty
  std::vector<std::vector<float>> uv_sets;  // each 2 per vertex
  std::vector<uint32_t> indices;            // 3 per triangle, each < vertex count
  int32_t material = -1;                    // index into Scene::materials, or -1
  std::size_t num_vertices() const { return positions.size() / 3; }
  std::size_t num_triangles() const { return indices.size() / 3; }
};

struct Node {
  std::string name;
  int32_t parent = -1;  // index of the parent node, -1 for a root; parent links are acyclic
  std::array<float, 16> matrix = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // column-major
  std::vector<uint32_t> meshes;  // indices into Scene::meshes
};

// What the conversion did not carry, counted (the stats' "dropped"), never silently lost.
struct Dropped {
  uint32_t animations = 0;
  uint32_t skinned_meshes = 0;  // meshes with bones (the geometry is kept, in bind pose)
  uint32_t cameras = 0;
  uint32_t lights = 0;
  uint32_t point_line_meshes = 0;  // meshes of points or lines (no surface to parameterize)
  uint32_t uv_sets = 0;            // UV sets beyond the message's limit, or 3D UVs' third axis
  uint32_t textures = 0;           // texture references that could not be carried
  uint32_t morph_targets = 0;      // meshes' animation (morph) targets
};

struct Scene {
  std::vector<Node> nodes;  // nodes[0] is not special: every node with parent -1 is a root
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  Dropped dropped;
  std::vector<std::string> notes;  // what the importer said (bounded; for the stats)
  std::size_t num_triangles() const;
  std::size_t num_vertices() const;
};

}  // namespace unfold::scene
