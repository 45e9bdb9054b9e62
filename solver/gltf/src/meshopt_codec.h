// EXT_meshopt_compression: buffer views decoded with meshoptimizer (vertex / index codecs and
// the octahedral, quaternion and exponential filters) and written back uncompressed.
#pragma once

#include "model.h"

namespace unfold::gltf {

// Where read.cc records a fallback buffer's real byteLength (tinygltf would refuse a buffer
// without data, so read.cc gives it one placeholder byte).
inline constexpr const char* kMeshoptLengthKey = "unfold_byteLength";

// Decodes every compressed buffer view into a buffer of its own and removes the extension
// (from the views, buffers, extensionsUsed and extensionsRequired). *found: any were there.
Status decode_meshopt_views(tinygltf::Model* model, bool* found);

}  // namespace unfold::gltf
