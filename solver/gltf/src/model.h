// Internal: the Asset's state (a tinygltf::Model plus what tinygltf does not keep), and the
// accessor helpers every stage uses. Only this library's .cc files include tiny_gltf.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tinygltf_config.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/status.h"

namespace unfold::gltf {

// Where an image's bytes came from; they are kept encoded (PNG, JPEG, ...), never decoded.
enum class ImageOrigin { kBufferView, kDataUri, kExternal };

struct ImageSource {
  ImageOrigin origin = ImageOrigin::kBufferView;
  std::string uri;             // kExternal: as written in the file (percent-encoded)
  std::vector<uint8_t> bytes;  // kDataUri, kExternal
};

struct Asset::Impl {
  tinygltf::Model model;
  std::vector<ImageSource> images;  // parallel to model.images
  bool had_draco = false;
  // Accessors that mesh primitives referenced when read: the only ones write_asset may drop
  // once nothing references them any more (unknown extensions may reference others).
  std::vector<bool> mesh_accessor;
  // Per mesh: the stats JSON text to put in extras.unfold (empty: none).
  std::vector<std::string> mesh_extras;
};

// Accessor data, tightly packed (count * element_size bytes), sparse substitution applied.
struct AccessorData {
  int count = 0;
  int components = 0;       // 1 (SCALAR) .. 16 (MAT4)
  int component_type = 0;   // TINYGLTF_COMPONENT_TYPE_*
  int component_size = 0;   // bytes
  bool normalized = false;
  std::vector<uint8_t> bytes;

  int element_size() const { return components * component_size; }
  // Component c of element i as a double (normalized integers mapped to [0,1] / [-1,1]).
  double get(int i, int c) const;
  // Component c of element i as an integer (for indices, joints).
  uint32_t get_uint(int i, int c) const;
};

int component_count(int type);          // TINYGLTF_TYPE_* -> 1..16, 0 when unknown
int component_byte_size(int component_type);  // 0 when unknown

// `count` zeroed elements of `components` values of `component_type` (TINYGLTF_COMPONENT_TYPE_*),
// to fill in before add_accessor.
AccessorData make_accessor_data(std::size_t count, int components, int component_type);

// Reads accessor `index`, checking every index and byte range. `what` names it in errors
// ("mesh 0 primitive 1 POSITION").
Status read_accessor(const tinygltf::Model& model, int index, const std::string& what,
                     AccessorData* out);

// Recomputes min/max of accessor `index` from its data (component-type units).
void recompute_bounds(tinygltf::Model* model, int index);

// Appends `data` as a new buffer view (in a new buffer of its own) and accessor; returns the
// accessor index. Vertex attributes get a 4-byte aligned stride. min/max are set when
// `with_bounds` (required for POSITION).
int add_accessor(tinygltf::Model* model, const AccessorData& data, int type, bool vertex_attribute,
                 bool with_bounds);

// URI percent-decoding ("a%20b.bin" -> "a b.bin"), shared by the reader and the writer.
std::string percent_decode(const std::string& s);

// Appends a buffer holding `bytes` and a buffer view over all of it (with `target`, 0 = none);
// returns the view's index.
int add_buffer_view(tinygltf::Model* model, std::vector<uint8_t> bytes, int target = 0);

}  // namespace unfold::gltf
