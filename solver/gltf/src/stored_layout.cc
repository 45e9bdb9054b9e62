// stored_layouts (gltf_asset.h): the new UVs as a reader of the written file gets them. Which
// TEXCOORD set is ours comes from the file itself (extras.unfold.primitives of each mesh, what
// unwrap_asset wrote there), so the same code measures a freshly unwrapped asset and one read
// back from disk (Draco and normalized-integer accessors decoded by read_accessor / read.cc).
#include "model.h"
#include "unfold/gltf/gltf_asset.h"

namespace unfold::gltf {
namespace {

// Primitive -> TEXCOORD slot of the parameterized primitives named in the mesh's extras text.
std::map<int, int> our_slots(const std::string& extras_text) {
  std::map<int, int> out;
  const nlohmann::json extras = nlohmann::json::parse(extras_text, nullptr, false);
  if (!extras.is_object() || !extras.contains("primitives") || !extras["primitives"].is_array()) return out;
  for (const auto& p : extras["primitives"]) {
    if (!p.is_object() || p.value("status", "") != "parameterized") continue;
    const int prim = p.value("primitive", -1), slot = p.value("texcoord", -1);
    if (prim >= 0 && slot >= 0) out[prim] = slot;
  }
  return out;
}

// The same from the parsed file (tinygltf keeps a mesh's extras as a Value).
std::map<int, int> our_slots(const tinygltf::Value& extras) {
  std::map<int, int> out;
  if (!extras.IsObject() || !extras.Has("unfold")) return out;
  const tinygltf::Value& prims = extras.Get("unfold").Get("primitives");
  if (!prims.IsArray()) return out;
  for (std::size_t i = 0; i < prims.ArrayLen(); ++i) {
    const tinygltf::Value& p = prims.Get(static_cast<int>(i));
    if (!p.IsObject() || !p.Get("status").IsString() || p.Get("status").Get<std::string>() != "parameterized") continue;
    if (p.Get("primitive").IsNumber() && p.Get("texcoord").IsNumber())
      out[p.Get("primitive").GetNumberAsInt()] = p.Get("texcoord").GetNumberAsInt();
  }
  return out;
}

}  // namespace

StatusOr<std::vector<StoredLayout>> stored_layouts(const Asset& asset) {
  const Asset::Impl& impl = asset.impl();
  const tinygltf::Model& model = impl.model;
  std::vector<StoredLayout> out;
  for (int m = 0; m < int(model.meshes.size()); ++m) {
    const bool unwrapped = m < int(impl.mesh_extras.size()) && !impl.mesh_extras[m].empty();
    const std::map<int, int> slots = unwrapped ? our_slots(impl.mesh_extras[m]) : our_slots(model.meshes[m].extras);
    if (slots.empty()) continue;
    StoredLayout layout;
    layout.mesh = m;
    for (const auto& [p, slot] : slots) {
      if (p >= int(model.meshes[m].primitives.size())) continue;
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      auto pos = prim.attributes.find("POSITION");
      auto tex = prim.attributes.find("TEXCOORD_" + std::to_string(slot));
      if (pos == prim.attributes.end() || tex == prim.attributes.end() || prim.indices < 0 ||
          prim.mode != TINYGLTF_MODE_TRIANGLES) {
        return InvalidMesh(what + ": the parameterized primitive lost its attributes");
      }
      AccessorData pd, td, id;
      if (Status s = read_accessor(model, pos->second, what + " POSITION", &pd); !s.ok()) return s;
      if (Status s = read_accessor(model, tex->second, what + " TEXCOORD", &td); !s.ok()) return s;
      if (Status s = read_accessor(model, prim.indices, what + " indices", &id); !s.ok()) return s;
      if (pd.count != td.count || pd.components != 3 || td.components != 2)
        return InvalidMesh(what + ": POSITION and TEXCOORD do not match");
      const int base = static_cast<int>(layout.mesh_data.positions.size());
      for (int i = 0; i < pd.count; ++i) {
        layout.mesh_data.positions.push_back({pd.get(i, 0), pd.get(i, 1), pd.get(i, 2)});
        layout.uv.push_back({td.get(i, 0), 1.0 - td.get(i, 1)});  // v up, as the atlas has it
      }
      for (int t = 0; t + 2 < id.count; t += 3) {
        std::vector<int> tri(3);
        for (int c = 0; c < 3; ++c) {
          const uint32_t v = id.get_uint(t + c, 0);
          if (v >= static_cast<uint32_t>(pd.count)) return InvalidMesh(what + ": index out of range");
          tri[c] = base + static_cast<int>(v);
        }
        layout.mesh_data.add_face(tri);
      }
    }
    out.push_back(std::move(layout));
  }
  return out;
}

}  // namespace unfold::gltf
