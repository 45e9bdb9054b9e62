// Accessor reading with explicit range checks (glTF 2.0 §3.6, sparse §3.6.2.3), and appending new
// accessors. Every byte offset is checked in 64-bit arithmetic before it is used.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "model.h"

namespace unfold::gltf {
namespace {

constexpr uint64_t kMaxAccessorBytes = uint64_t{1} << 30;

std::string str(uint64_t v) { return std::to_string(v); }

// Checks that [offset, offset + length) lies in buffer view `view_index`'s buffer; returns the
// start of the view's bytes.
Status view_bytes(const tinygltf::Model& model, int view_index, const std::string& what,
                  const uint8_t** data, uint64_t* length) {
  if (view_index < 0 || view_index >= static_cast<int>(model.bufferViews.size())) {
    return InvalidMesh(what + ": bufferView " + std::to_string(view_index) + " does not exist");
  }
  const tinygltf::BufferView& view = model.bufferViews[view_index];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) {
    return InvalidMesh(what + ": bufferView " + std::to_string(view_index) + " names buffer " +
                       std::to_string(view.buffer) + ", which does not exist");
  }
  const auto& buffer = model.buffers[view.buffer].data;
  const uint64_t end = uint64_t{view.byteOffset} + uint64_t{view.byteLength};
  if (end > buffer.size()) {
    return InvalidMesh(what + ": bufferView " + std::to_string(view_index) + " (bytes " +
                       str(view.byteOffset) + ".." + str(end) + ") runs past the end of buffer " +
                       std::to_string(view.buffer) + " (" + str(buffer.size()) + " bytes)");
  }
  *data = buffer.data() + view.byteOffset;
  *length = view.byteLength;
  return Status::Ok();
}

}  // namespace

int component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

int component_byte_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;  // DOUBLE and INT are not glTF 2.0 accessor types
  }
}

double AccessorData::get(int i, int c) const {
  const uint8_t* p = bytes.data() + (static_cast<std::size_t>(i) * components + c) * component_size;
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const auto v = static_cast<int8_t>(*p);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? v / 4294967295.0 : v;
    }
    default:
      return 0;
  }
}

uint32_t AccessorData::get_uint(int i, int c) const {
  const uint8_t* p = bytes.data() + (static_cast<std::size_t>(i) * components + c) * component_size;
  switch (component_size) {
    case 1: return *p;
    case 2: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

Status read_accessor(const tinygltf::Model& model, int index, const std::string& what_in,
                     AccessorData* out) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size())) {
    return InvalidMesh(what_in + ": accessor " + std::to_string(index) + " does not exist");
  }
  const std::string what = what_in + " (accessor " + std::to_string(index) + ")";
  const tinygltf::Accessor& a = model.accessors[index];
  AccessorData d;
  d.components = component_count(a.type);
  d.component_size = component_byte_size(a.componentType);
  d.component_type = a.componentType;
  d.normalized = a.normalized;
  if (d.components == 0) return InvalidMesh(what + ": unknown type");
  if (d.component_size == 0) {
    return InvalidMesh(what + ": unknown componentType " + std::to_string(a.componentType));
  }
  const uint64_t element = static_cast<uint64_t>(d.element_size());
  if (a.count < 1) return InvalidMesh(what + ": count must be at least 1");
  if (uint64_t{a.count} * element > kMaxAccessorBytes) {
    return InvalidMesh(what + ": count " + str(a.count) + " is too large");
  }
  d.count = static_cast<int>(a.count);
  d.bytes.assign(static_cast<std::size_t>(a.count * element), 0);

  if (a.bufferView >= 0) {
    const uint8_t* data = nullptr;
    uint64_t length = 0;
    if (Status s = view_bytes(model, a.bufferView, what, &data, &length); !s.ok()) return s;
    const int declared = model.bufferViews[a.bufferView].byteStride;
    const uint64_t stride = declared > 0 ? static_cast<uint64_t>(declared) : element;
    if (stride < element) {
      return InvalidMesh(what + ": byteStride " + str(stride) + " is less than the element size " +
                         str(element));
    }
    const uint64_t last = uint64_t{a.byteOffset} + (uint64_t{a.count} - 1) * stride + element;
    if (last > length) {
      return InvalidMesh(what + ": needs bytes up to " + str(last) + " of bufferView " +
                         std::to_string(a.bufferView) + ", which has " + str(length));
    }
    for (uint64_t i = 0; i < a.count; ++i) {
      std::memcpy(d.bytes.data() + i * element, data + a.byteOffset + i * stride, element);
    }
  }

  if (a.sparse.isSparse) {
    const auto& sp = a.sparse;
    if (sp.count < 1 || static_cast<uint64_t>(sp.count) > a.count) {
      return InvalidMesh(what + ": sparse.count " + std::to_string(sp.count) +
                         " is outside [1, count]");
    }
    const int index_size = component_byte_size(sp.indices.componentType);
    if (index_size == 0 || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
        sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
        sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
      return InvalidMesh(what + ": sparse.indices.componentType must be an unsigned integer type");
    }
    const uint8_t* idata = nullptr;
    uint64_t ilength = 0;
    if (Status s = view_bytes(model, sp.indices.bufferView, what + " sparse.indices", &idata,
                              &ilength);
        !s.ok()) {
      return s;
    }
    const uint8_t* vdata = nullptr;
    uint64_t vlength = 0;
    if (Status s =
            view_bytes(model, sp.values.bufferView, what + " sparse.values", &vdata, &vlength);
        !s.ok()) {
      return s;
    }
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0 ||
        uint64_t(sp.indices.byteOffset) + uint64_t(sp.count) * index_size > ilength ||
        uint64_t(sp.values.byteOffset) + uint64_t(sp.count) * element > vlength) {
      return InvalidMesh(what + ": sparse indices or values run past their bufferView");
    }
    for (int k = 0; k < sp.count; ++k) {
      const uint8_t* ip = idata + sp.indices.byteOffset + uint64_t(k) * index_size;
      uint32_t target = 0;
      if (index_size == 1) {
        target = *ip;
      } else if (index_size == 2) {
        uint16_t v;
        std::memcpy(&v, ip, 2);
        target = v;
      } else {
        std::memcpy(&target, ip, 4);
      }
      if (target >= a.count) {
        return InvalidMesh(what + ": sparse index " + str(target) + " is past the count " +
                           str(a.count));
      }
      std::memcpy(d.bytes.data() + uint64_t(target) * element,
                  vdata + sp.values.byteOffset + uint64_t(k) * element, element);
    }
  }
  *out = std::move(d);
  return Status::Ok();
}

namespace {
void bounds_of(const AccessorData& data, std::vector<double>* lo, std::vector<double>* hi) {
  lo->assign(data.components, std::numeric_limits<double>::infinity());
  hi->assign(data.components, -std::numeric_limits<double>::infinity());
  AccessorData raw = data;  // bounds are raw integers for normalized types
  raw.normalized = false;
  for (int i = 0; i < data.count; ++i) {
    for (int c = 0; c < data.components; ++c) {
      const double v = raw.get(i, c);
      (*lo)[c] = std::min((*lo)[c], v);
      (*hi)[c] = std::max((*hi)[c], v);
    }
  }
}
}  // namespace

void recompute_bounds(tinygltf::Model* model, int index) {
  AccessorData data;
  if (!read_accessor(*model, index, "accessor", &data).ok()) return;
  tinygltf::Accessor& a = model->accessors[index];
  bounds_of(data, &a.minValues, &a.maxValues);
}

AccessorData make_accessor_data(std::size_t count, int components, int component_type) {
  AccessorData d;
  d.count = static_cast<int>(count);
  d.components = components;
  d.component_type = component_type;
  d.component_size = component_byte_size(component_type);
  d.bytes.assign(count * static_cast<std::size_t>(components * d.component_size), 0);
  return d;
}

int add_accessor(tinygltf::Model* model, const AccessorData& data, int type, bool vertex_attribute,
                 bool with_bounds) {
  const int element = data.element_size();
  const int stride = vertex_attribute ? (element + 3) / 4 * 4 : element;
  tinygltf::Buffer buffer;
  buffer.data.assign(static_cast<std::size_t>(stride) * data.count, 0);
  for (int i = 0; i < data.count; ++i) {
    std::memcpy(buffer.data.data() + std::size_t(i) * stride,
                data.bytes.data() + std::size_t(i) * element, element);
  }
  model->buffers.push_back(std::move(buffer));

  tinygltf::BufferView view;
  view.buffer = static_cast<int>(model->buffers.size()) - 1;
  view.byteOffset = 0;
  view.byteLength = model->buffers.back().data.size();
  view.byteStride = stride != element ? stride : 0;
  view.target = vertex_attribute ? TINYGLTF_TARGET_ARRAY_BUFFER : TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
  model->bufferViews.push_back(std::move(view));

  tinygltf::Accessor a;
  a.bufferView = static_cast<int>(model->bufferViews.size()) - 1;
  a.byteOffset = 0;
  a.componentType = data.component_type;
  a.normalized = data.normalized;
  a.count = static_cast<std::size_t>(data.count);
  a.type = type;
  if (with_bounds && data.count > 0) bounds_of(data, &a.minValues, &a.maxValues);
  model->accessors.push_back(std::move(a));
  return static_cast<int>(model->accessors.size()) - 1;
}

}  // namespace unfold::gltf
