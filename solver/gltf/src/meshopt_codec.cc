// EXT_meshopt_compression (Khronos vendor extension spec): each compressed view names a source
// range, a count, a stride, a mode (ATTRIBUTES / TRIANGLES / INDICES) and an optional filter.
// Every range and size is checked before meshoptimizer sees it; a decoder error is an error.
#include "meshopt_codec.h"

#include <algorithm>
#include <meshoptimizer.h>

namespace unfold::gltf {
namespace {

constexpr const char* kMeshopt = "EXT_meshopt_compression";

int get_int(const tinygltf::Value& o, const char* key, int fallback) {
  const tinygltf::Value& v = o.Get(key);
  return v.IsInt() ? v.Get<int>() : (v.IsNumber() ? static_cast<int>(v.GetNumberAsDouble()) : fallback);
}
std::string get_string(const tinygltf::Value& o, const char* key) {
  const tinygltf::Value& v = o.Get(key);
  return v.IsString() ? v.Get<std::string>() : std::string();
}

Status decode_view(tinygltf::Model* model, int index) {
  const tinygltf::BufferView& view = model->bufferViews[index];
  const std::string what = "bufferView " + std::to_string(index) + " (" + kMeshopt + ")";
  const tinygltf::Value& ext = view.extensions.at(kMeshopt);
  const int buffer = get_int(ext, "buffer", -1);
  const int offset = get_int(ext, "byteOffset", 0);
  const int length = get_int(ext, "byteLength", -1);
  const int stride = get_int(ext, "byteStride", -1);
  const int count = get_int(ext, "count", -1);
  const std::string mode = get_string(ext, "mode");
  const std::string filter = get_string(ext, "filter");
  if (buffer < 0 || buffer >= int(model->buffers.size())) {
    return InvalidMesh(what + ": buffer " + std::to_string(buffer) + " does not exist");
  }
  const auto& src = model->buffers[buffer].data;
  if (offset < 0 || length < 0 || uint64_t(offset) + uint64_t(length) > src.size()) {
    return InvalidMesh(what + ": the compressed range lies outside buffer " + std::to_string(buffer));
  }
  if (count < 1 || stride < 1 || stride > 256 || uint64_t(count) * stride > (uint64_t{1} << 30)) {
    return InvalidMesh(what + ": bad count " + std::to_string(count) + " or byteStride " +
                       std::to_string(stride));
  }
  const std::size_t size = std::size_t(count) * stride;
  if (size != view.byteLength) {
    return InvalidMesh(what + ": count * byteStride = " + std::to_string(size) +
                       " differs from the view's byteLength " + std::to_string(view.byteLength));
  }
  std::vector<unsigned char> out(size);
  const unsigned char* data = src.data() + offset;
  int rc = -1;
  if (mode == "ATTRIBUTES") {
    if (stride % 4 != 0) return InvalidMesh(what + ": ATTRIBUTES needs a byteStride multiple of 4");
    rc = meshopt_decodeVertexBuffer(out.data(), count, stride, data, length);
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4) return InvalidMesh(what + ": indices need byteStride 2 or 4");
    if (mode == "TRIANGLES") {
      if (count % 3 != 0) return InvalidMesh(what + ": TRIANGLES count is not a multiple of 3");
      rc = meshopt_decodeIndexBuffer(out.data(), count, stride, data, length);
    } else {
      rc = meshopt_decodeIndexSequence(out.data(), count, stride, data, length);
    }
  } else {
    return InvalidMesh(what + ": unknown mode '" + mode + "'");
  }
  if (rc != 0) return InvalidMesh(what + ": meshopt decoding failed (" + std::to_string(rc) + ")");
  if (filter == "OCTAHEDRAL") {
    if (mode != "ATTRIBUTES" || (stride != 4 && stride != 8)) {
      return InvalidMesh(what + ": OCTAHEDRAL needs ATTRIBUTES with byteStride 4 or 8");
    }
    meshopt_decodeFilterOct(out.data(), count, stride);
  } else if (filter == "QUATERNION") {
    if (mode != "ATTRIBUTES" || stride != 8) {
      return InvalidMesh(what + ": QUATERNION needs ATTRIBUTES with byteStride 8");
    }
    meshopt_decodeFilterQuat(out.data(), count, stride);
  } else if (filter == "EXPONENTIAL") {
    if (mode != "ATTRIBUTES" || stride % 4 != 0) {
      return InvalidMesh(what + ": EXPONENTIAL needs ATTRIBUTES with a byteStride multiple of 4");
    }
    meshopt_decodeFilterExp(out.data(), count, stride);
  } else if (!filter.empty() && filter != "NONE") {
    return InvalidMesh(what + ": unknown filter '" + filter + "'");
  }
  tinygltf::Buffer decoded;
  decoded.data = std::move(out);
  model->buffers.push_back(std::move(decoded));
  tinygltf::BufferView& v = model->bufferViews[index];
  v.buffer = static_cast<int>(model->buffers.size()) - 1;
  v.byteOffset = 0;
  v.extensions.erase(kMeshopt);
  return Status::Ok();
}

}  // namespace

Status decode_meshopt_views(tinygltf::Model* model, bool* found) {
  *found = false;
  for (std::size_t i = 0; i < model->bufferViews.size(); ++i) {
    if (!model->bufferViews[i].extensions.count(kMeshopt)) continue;
    *found = true;
    if (Status s = decode_view(model, static_cast<int>(i)); !s.ok()) return s;
  }
  for (auto& buffer : model->buffers) buffer.extensions.erase(kMeshopt);
  for (auto* list : {&model->extensionsUsed, &model->extensionsRequired}) {
    list->erase(std::remove(list->begin(), list->end(), kMeshopt), list->end());
  }
  return Status::Ok();
}

}  // namespace unfold::gltf
