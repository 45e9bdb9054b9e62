// KHR_draco_mesh_compression: decoding into plain accessors (with explicit checks: a failed or
// short decode is an error, never an empty mesh) and encoding a primitive with Draco's encoder.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "model.h"

namespace unfold::gltf {

// Where read.cc puts a Draco primitive's "indices" (tinygltf would refuse them, see read.cc).
inline constexpr const char* kDracoIndicesKey = "unfold_indices";

// Decodes every Draco primitive of `model` into new plain accessors and removes the extension
// (from the primitives and from extensionsUsed / extensionsRequired). *found: any were there.
Status decode_draco_primitives(tinygltf::Model* model, bool* found);

struct DracoBits {
  int position = 16, texcoord = 14, normal = 10, color = 10, generic = 12;
};

// A quantization grid shared by several primitives (Draco's own is each attribute's bounding
// box): vertices that two primitives of a glTF mesh share decode to the same values in both.
struct DracoGrid {
  bool set = false;
  float origin[3] = {0, 0, 0};
  float range = 0;
  // Grows the box to hold `dims` components at p.
  void include(const double* p, int dims);
};
struct DracoGrids {
  DracoGrid position, texcoord;
};

// One Draco-compressed primitive: the bytes for a new buffer view, the attribute name -> Draco
// unique id map of the extension JSON, and the decoded counts for the accessors.
struct DracoEncoded {
  std::vector<uint8_t> bytes;
  std::map<std::string, int> attribute_ids;
  int num_points = 0;
  int num_indices = 0;
};

// Encodes an indexed TRIANGLES primitive (no morph targets). The result is decoded again to
// check it and to learn the counts (the encoder may reorder or split points).
// grids: POSITION and TEXCOORD_n on these grids instead of their own boxes (when set).
Status encode_draco_primitive(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                              const DracoBits& bits, const DracoGrids& grids, const std::string& what,
                              DracoEncoded* out);

// Decodes Draco bytes into a triangle soup, for tests and verification: positions (xyz) and
// the named attribute's float values by glTF attribute name. Returns false on failure.
bool decode_draco_bytes(const std::vector<uint8_t>& bytes, int* num_points, int* num_faces);

}  // namespace unfold::gltf
