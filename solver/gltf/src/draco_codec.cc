// KHR_draco_mesh_compression (Khronos extension spec): decode with explicit size checks, encode
// with draco::Encoder. The extension JSON is read and written here, not by tinygltf.
#include "draco_codec.h"

#include <algorithm>
#include <cstring>
#include <memory>

#include "draco/compression/decode.h"
#include "draco/compression/encode.h"
#include "draco/core/decoder_buffer.h"
#include "draco/core/encoder_buffer.h"
#include "draco/mesh/mesh.h"

namespace unfold::gltf {
namespace {

constexpr const char* kDraco = "KHR_draco_mesh_compression";

template <class T>
bool convert_all(const draco::Mesh& mesh, const draco::PointAttribute& att, int components,
                 std::vector<uint8_t>* out) {
  out->assign(std::size_t(mesh.num_points()) * components * sizeof(T), 0);
  T values[16] = {};
  for (draco::PointIndex i(0); i < mesh.num_points(); ++i) {
    const draco::AttributeValueIndex v = att.mapped_index(i);
    if (v.value() >= att.size()) return false;
    if (!att.ConvertValue<T>(v, static_cast<int8_t>(components), values)) return false;
    std::memcpy(out->data() + std::size_t(i.value()) * components * sizeof(T), values,
                components * sizeof(T));
  }
  return true;
}

bool convert_attribute(const draco::Mesh& mesh, const draco::PointAttribute& att,
                       int component_type, int components, std::vector<uint8_t>* out) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return convert_all<int8_t>(mesh, att, components, out);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return convert_all<uint8_t>(mesh, att, components, out);
    case TINYGLTF_COMPONENT_TYPE_SHORT: return convert_all<int16_t>(mesh, att, components, out);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return convert_all<uint16_t>(mesh, att, components, out);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return convert_all<uint32_t>(mesh, att, components, out);
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return convert_all<float>(mesh, att, components, out);
    default: return false;
  }
}

// Points the accessor at `bytes` in a new buffer and buffer view.
void replace_accessor_data(tinygltf::Model* model, int accessor, std::vector<uint8_t> bytes,
                           std::size_t count, int target) {
  const int view = add_buffer_view(model, std::move(bytes), target);
  tinygltf::Accessor& a = model->accessors[accessor];
  a.bufferView = view;
  a.byteOffset = 0;
  a.count = count;
  a.sparse = tinygltf::Accessor().sparse;
}

Status decode_primitive(tinygltf::Model* model, tinygltf::Primitive* prim, const std::string& what) {
  const tinygltf::Value& ext = prim->extensions.at(kDraco);
  const tinygltf::Value& view_value = ext.Get("bufferView");
  const tinygltf::Value& attributes = ext.Get("attributes");
  if (!view_value.IsInt() || !attributes.IsObject()) {
    return InvalidMesh(what + ": " + kDraco + " needs an integer bufferView and an attributes object");
  }
  const tinygltf::Value& hidden = ext.Get(kDracoIndicesKey);
  if (hidden.IsInt()) prim->indices = hidden.Get<int>();
  const int view_index = view_value.Get<int>();
  if (view_index < 0 || view_index >= static_cast<int>(model->bufferViews.size())) {
    return InvalidMesh(what + ": " + kDraco + " bufferView " + std::to_string(view_index) +
                       " does not exist");
  }
  const tinygltf::BufferView& view = model->bufferViews[view_index];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model->buffers.size()) ||
      uint64_t{view.byteOffset} + uint64_t{view.byteLength} >
          model->buffers[view.buffer].data.size()) {
    return InvalidMesh(what + ": " + kDraco + " bufferView " + std::to_string(view_index) +
                       " lies outside its buffer");
  }

  draco::DecoderBuffer input;
  input.Init(reinterpret_cast<const char*>(model->buffers[view.buffer].data.data() + view.byteOffset),
             view.byteLength);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&input);
  if (!decoded.ok()) {
    return InvalidMesh(what + ": Draco decoding failed: " + decoded.status().error_msg_string());
  }
  const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  if (!mesh || mesh->num_faces() == 0 || mesh->num_points() == 0) {
    return InvalidMesh(what + ": Draco data decoded to an empty mesh");
  }
  const std::size_t points = mesh->num_points();
  for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (mesh->face(f)[c].value() >= points) {
        return InvalidMesh(what + ": Draco face " + std::to_string(f.value()) +
                           " uses a point past the decoded point count");
      }
    }
  }

  // Indices.
  const std::size_t num_indices = std::size_t(mesh->num_faces()) * 3;
  if (prim->indices >= 0) {
    if (prim->indices >= static_cast<int>(model->accessors.size())) {
      return InvalidMesh(what + ": indices accessor does not exist");
    }
  }
  // The decoded counts win over the accessors' (the encoder may split points; some exporters
  // then kept the original counts, e.g. the Khronos CesiumMilkTruck sample).
  int index_type = prim->indices >= 0 ? model->accessors[prim->indices].componentType
                                      : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  const int index_size = component_byte_size(index_type);
  if (index_type == TINYGLTF_COMPONENT_TYPE_FLOAT || index_size == 0 ||
      (index_size < 4 && points > (std::size_t{1} << (8 * index_size)))) {
    return InvalidMesh(what + ": the indices accessor's componentType cannot hold " +
                       std::to_string(points) + " Draco points");
  }
  std::vector<uint8_t> index_bytes(num_indices * index_size);
  for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = mesh->face(f)[c].value();
      uint8_t* p = index_bytes.data() + (std::size_t(f.value()) * 3 + c) * index_size;
      if (index_size == 1) {
        *p = static_cast<uint8_t>(v);
      } else if (index_size == 2) {
        const auto v16 = static_cast<uint16_t>(v);
        std::memcpy(p, &v16, 2);
      } else {
        std::memcpy(p, &v, 4);
      }
    }
  }

  // Attributes: check everything before changing the model.
  struct Decoded {
    int accessor;
    std::vector<uint8_t> bytes;
  };
  std::vector<Decoded> decoded_attributes;
  for (const auto& [name, id] : attributes.Get<tinygltf::Value::Object>()) {
    auto it = prim->attributes.find(name);
    if (it == prim->attributes.end() || !id.IsInt()) {
      return InvalidMesh(what + ": " + kDraco + " attribute " + name +
                         " is not an attribute of the primitive");
    }
    if (it->second < 0 || it->second >= static_cast<int>(model->accessors.size())) {
      return InvalidMesh(what + ": " + name + " accessor does not exist");
    }
    const tinygltf::Accessor& a = model->accessors[it->second];
    const draco::PointAttribute* att = mesh->GetAttributeByUniqueId(id.Get<int>());
    if (att == nullptr) {
      return InvalidMesh(what + ": " + name + ": Draco attribute id " +
                         std::to_string(id.Get<int>()) + " is not in the Draco data");
    }
    const int components = component_count(a.type);
    if (components == 0 || att->num_components() != components) {
      return InvalidMesh(what + ": " + name + ": Draco attribute has " +
                         std::to_string(att->num_components()) + " components, the accessor " +
                         std::to_string(components));
    }
    Decoded d{it->second, {}};
    if (!convert_attribute(*mesh, *att, a.componentType, components, &d.bytes)) {
      return InvalidMesh(what + ": " + name + ": Draco values cannot be converted to the accessor's type");
    }
    decoded_attributes.push_back(std::move(d));
  }

  if (prim->indices < 0) {
    tinygltf::Accessor a;
    a.componentType = index_type;
    a.type = TINYGLTF_TYPE_SCALAR;
    model->accessors.push_back(a);
    prim->indices = static_cast<int>(model->accessors.size()) - 1;
  }
  replace_accessor_data(model, prim->indices, std::move(index_bytes), num_indices,
                        TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  if (!model->accessors[prim->indices].minValues.empty()) recompute_bounds(model, prim->indices);
  for (Decoded& d : decoded_attributes) {
    replace_accessor_data(model, d.accessor, std::move(d.bytes), points, TINYGLTF_TARGET_ARRAY_BUFFER);
    // The file's bounds are those of the data before quantization: make them the decoded data's.
    const tinygltf::Accessor& a = model->accessors[d.accessor];
    if (!a.minValues.empty() || !a.maxValues.empty()) recompute_bounds(model, d.accessor);
  }
  prim->extensions.erase(kDraco);
  return Status::Ok();
}

void erase_name(std::vector<std::string>* names, const std::string& name) {
  names->erase(std::remove(names->begin(), names->end(), name), names->end());
}

draco::DataType draco_type(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return draco::DT_INT8;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return draco::DT_UINT8;
    case TINYGLTF_COMPONENT_TYPE_SHORT: return draco::DT_INT16;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return draco::DT_UINT16;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return draco::DT_UINT32;
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return draco::DT_FLOAT32;
    default: return draco::DT_INVALID;
  }
}

draco::GeometryAttribute::Type draco_semantic(const std::string& name) {
  if (name == "POSITION") return draco::GeometryAttribute::POSITION;
  if (name == "NORMAL") return draco::GeometryAttribute::NORMAL;
  if (name.rfind("TEXCOORD_", 0) == 0) return draco::GeometryAttribute::TEX_COORD;
  if (name.rfind("COLOR_", 0) == 0) return draco::GeometryAttribute::COLOR;
  return draco::GeometryAttribute::GENERIC;
}

}  // namespace

Status decode_draco_primitives(tinygltf::Model* model, bool* found) {
  *found = false;
  // Primitives sharing one Draco buffer view share their accessors: decode each view once.
  std::map<int, std::pair<int, int>> decoded_views;  // view -> (mesh, primitive)
  for (std::size_t m = 0; m < model->meshes.size(); ++m) {
    for (std::size_t p = 0; p < model->meshes[m].primitives.size(); ++p) {
      tinygltf::Primitive& prim = model->meshes[m].primitives[p];
      auto it = prim.extensions.find(kDraco);
      if (it == prim.extensions.end()) continue;
      *found = true;
      const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      // A copy: decoding erases the extension value.
      const int view = it->second.Get("bufferView").IsInt() ? it->second.Get("bufferView").Get<int>() : -1;
      if (view >= 0 && decoded_views.count(view)) {
        const auto [m0, p0] = decoded_views[view];
        const tinygltf::Primitive& first = model->meshes[m0].primitives[p0];
        if (first.attributes != prim.attributes) {
          return InvalidMesh(what + ": shares a Draco bufferView with mesh " + std::to_string(m0) +
                             " primitive " + std::to_string(p0) + " but not its accessors");
        }
        prim.indices = first.indices;
        prim.extensions.erase(kDraco);
        continue;
      }
      if (Status s = decode_primitive(model, &prim, what); !s.ok()) return s;
      if (view >= 0) decoded_views[view] = {int(m), int(p)};
    }
  }
  erase_name(&model->extensionsUsed, kDraco);
  erase_name(&model->extensionsRequired, kDraco);
  return Status::Ok();
}

bool decode_draco_bytes(const std::vector<uint8_t>& bytes, int* num_points, int* num_faces) {
  draco::DecoderBuffer input;
  input.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&input);
  if (!decoded.ok() || !decoded.value()) return false;
  *num_points = static_cast<int>(decoded.value()->num_points());
  *num_faces = static_cast<int>(decoded.value()->num_faces());
  return true;
}

void DracoGrid::include(const double* p, int dims) {
  // The box as origin + range (a cube: Draco's explicit range is one number for all components).
  float hi[3];
  for (int d = 0; d < dims; ++d) hi[d] = set ? origin[d] + range : static_cast<float>(p[d]);
  for (int d = 0; d < dims; ++d) {
    const float lo = set ? std::min(origin[d], static_cast<float>(p[d])) : static_cast<float>(p[d]);
    hi[d] = std::max(hi[d], static_cast<float>(p[d]));
    origin[d] = lo;
  }
  range = 0;
  for (int d = 0; d < dims; ++d) range = std::max(range, hi[d] - origin[d]);
  set = true;
}

Status encode_draco_primitive(const tinygltf::Model& model, const tinygltf::Primitive& prim,
                              const DracoBits& bits, const DracoGrids& grids, const std::string& what,
                              DracoEncoded* out) {
  AccessorData indices;
  if (Status s = read_accessor(model, prim.indices, what + " indices", &indices); !s.ok()) return s;
  auto pos_it = prim.attributes.find("POSITION");
  if (pos_it == prim.attributes.end()) return InvalidMesh(what + ": no POSITION");
  AccessorData positions;
  if (Status s = read_accessor(model, pos_it->second, what + " POSITION", &positions); !s.ok()) {
    return s;
  }
  draco::Mesh mesh;
  mesh.set_num_points(positions.count);
  const int faces = indices.count / 3;
  mesh.SetNumFaces(faces);
  for (int f = 0; f < faces; ++f) {
    draco::Mesh::Face face;
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = indices.get_uint(3 * f + c, 0);
      if (v >= static_cast<uint32_t>(positions.count)) {
        return InvalidMesh(what + ": index " + std::to_string(v) + " is past the vertex count");
      }
      face[c] = draco::PointIndex(v);
    }
    mesh.SetFace(draco::FaceIndex(f), face);
  }
  for (const auto& [name, accessor] : prim.attributes) {
    AccessorData data;
    if (Status s = read_accessor(model, accessor, what + " " + name, &data); !s.ok()) return s;
    if (data.count != positions.count) {
      return InvalidMesh(what + ": " + name + " has " + std::to_string(data.count) +
                         " elements, POSITION " + std::to_string(positions.count));
    }
    draco::GeometryAttribute ga;
    ga.Init(draco_semantic(name), nullptr, static_cast<uint8_t>(data.components),
            draco_type(data.component_type), data.normalized, data.element_size(), 0);
    const int id = mesh.AddAttribute(ga, /*identity_mapping=*/true, data.count);
    if (id < 0) return Unsupported(what + ": Draco cannot store attribute " + name);
    draco::PointAttribute* att = mesh.attribute(id);
    for (int i = 0; i < data.count; ++i) {
      att->SetAttributeValue(draco::AttributeValueIndex(i),
                             data.bytes.data() + std::size_t(i) * data.element_size());
    }
    out->attribute_ids[name] = static_cast<int>(att->unique_id());
  }

  draco::Encoder encoder;
  if (grids.position.set) {
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, bits.position, 3,
                                             grids.position.origin, grids.position.range);
  } else {
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits.position);
  }
  if (grids.texcoord.set) {
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::TEX_COORD, bits.texcoord, 2,
                                             grids.texcoord.origin, grids.texcoord.range);
  } else {
    encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, bits.texcoord);
  }
  encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, bits.normal);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::COLOR, bits.color);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::GENERIC, bits.generic);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeMeshToBuffer(mesh, &buffer);
  if (!status.ok()) {
    return Unsupported(what + ": Draco encoding failed: " + status.error_msg_string());
  }
  out->bytes.assign(buffer.data(), buffer.data() + buffer.size());
  int points = 0, decoded_faces = 0;
  if (!decode_draco_bytes(out->bytes, &points, &decoded_faces)) {
    return Unsupported(what + ": the Draco encoder's output does not decode");
  }
  out->num_points = points;
  out->num_indices = decoded_faces * 3;
  return Status::Ok();
}

}  // namespace unfold::gltf
