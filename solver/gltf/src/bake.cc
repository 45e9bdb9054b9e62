// `"bake": true` (issue 20): the textures that re-unwrapped primitives sampled on their old
// TEXCOORD_0 re-sampled onto the new layout (unfold/uvimage/texture_bake.h), one new PNG per
// (glTF mesh, old texture): every mesh gets an atlas of its own, so a texture shared by two
// meshes becomes two images. Materials of the baked primitives point at the new textures on
// TEXCOORD_0 (cloned where a material is also used elsewhere); old textures, images and samplers
// that nothing references any more are dropped (with their buffer views, at write time).
// Normal maps (and textures inside material extensions) stay on the old set, which overwrite
// keeps as a second TEXCOORD: re-expressing tangent-space normals in the new tangent frames is
// not done, and the stats say so.
#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <string_view>

#include "model.h"
#include "unfold/uvimage/image_decode.h"
#include "unfold/uvimage/png.h"
#include "unfold/uvimage/texture_bake.h"
#include "unwrap_parts.h"

namespace unfold::gltf {
namespace {

using Json = nlohmann::json;

// The four baked slots of a material: name, texture index, texCoord, extensions.
struct Slot {
  const char* name;
  int* index;
  int* tex_coord;
  tinygltf::ExtensionMap* extensions;
};
std::vector<Slot> baked_slots(tinygltf::Material* m) {
  auto& pbr = m->pbrMetallicRoughness;
  return {{"baseColorTexture", &pbr.baseColorTexture.index, &pbr.baseColorTexture.texCoord,
           &pbr.baseColorTexture.extensions},
          {"metallicRoughnessTexture", &pbr.metallicRoughnessTexture.index,
           &pbr.metallicRoughnessTexture.texCoord, &pbr.metallicRoughnessTexture.extensions},
          {"occlusionTexture", &m->occlusionTexture.index, &m->occlusionTexture.texCoord,
           &m->occlusionTexture.extensions},
          {"emissiveTexture", &m->emissiveTexture.index, &m->emissiveTexture.texCoord,
           &m->emissiveTexture.extensions}};
}

using IndexFn = std::function<void(int*)>;

// Calls f(int* index) for every texture-info "index" inside a material extension's JSON.
void each_extension_texture(tinygltf::Value* v, const IndexFn& f) {
  if (v->IsObject()) {
    tinygltf::Value::Object o = v->Get<tinygltf::Value::Object>();
    bool changed = false;
    const bool texture_info = o.count("index") > 0 && o["index"].IsInt();
    for (auto& [k, child] : o) {
      if (texture_info && k == "index") {
        int i = child.Get<int>();
        f(&i);
        child = tinygltf::Value(i);
        changed = true;
      } else if (child.IsObject() || child.IsArray()) {
        each_extension_texture(&child, f);
        changed = true;
      }
    }
    if (changed) *v = tinygltf::Value(std::move(o));
  } else if (v->IsArray()) {
    tinygltf::Value::Array a = v->Get<tinygltf::Value::Array>();
    for (auto& child : a) each_extension_texture(&child, f);
    *v = tinygltf::Value(std::move(a));
  }
}

// Every texture reference of the model's materials: f(int* texture index).
void each_material_texture(tinygltf::Model* model, const IndexFn& f) {
  for (auto& mat : model->materials) {
    for (const Slot& s : baked_slots(&mat)) f(s.index);
    f(&mat.normalTexture.index);
    for (auto& [name, ext] : mat.extensions) each_extension_texture(&ext, f);
  }
}

// Image references of a texture: its source and any "source" in its extensions (EXT_texture_webp,
// KHR_texture_basisu, ...).
void each_texture_image(tinygltf::Texture* t, const IndexFn& f) {
  f(&t->source);
  for (auto& [name, ext] : t->extensions) {
    if (!ext.IsObject()) continue;
    tinygltf::Value::Object o = ext.Get<tinygltf::Value::Object>();
    auto it = o.find("source");
    if (it == o.end() || !it->second.IsInt()) continue;
    int i = it->second.Get<int>();
    f(&i);
    it->second = tinygltf::Value(i);
    ext = tinygltf::Value(std::move(o));
  }
}

StatusOr<std::string_view> image_bytes(const Asset::Impl& impl, int i) {
  const tinygltf::Model& model = impl.model;
  const tinygltf::Image& image = model.images[i];
  const ImageSource& src = impl.images[i];
  if (src.origin != ImageOrigin::kBufferView) {
    return std::string_view(reinterpret_cast<const char*>(src.bytes.data()), src.bytes.size());
  }
  if (image.bufferView < 0 || image.bufferView >= int(model.bufferViews.size())) {
    return InvalidMesh("image " + std::to_string(i) + ": bufferView does not exist");
  }
  const tinygltf::BufferView& view = model.bufferViews[image.bufferView];
  if (view.buffer < 0 || view.buffer >= int(model.buffers.size()) ||
      uint64_t{view.byteOffset} + view.byteLength > model.buffers[view.buffer].data.size()) {
    return InvalidMesh("image " + std::to_string(i) + ": bufferView lies outside its buffer");
  }
  return std::string_view(
      reinterpret_cast<const char*>(model.buffers[view.buffer].data.data()) + view.byteOffset,
      view.byteLength);
}

// Old and new UVs per corner of a baked primitive (TEXCOORD_0 new, TEXCOORD_slot old).
Status primitive_layouts(const tinygltf::Model& model, int m, int p, int old_slot,
                         uvimage::BakeTriangles* out) {
  const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
  const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
  auto nu = prim.attributes.find("TEXCOORD_0");
  auto ol = prim.attributes.find("TEXCOORD_" + std::to_string(old_slot));
  if (nu == prim.attributes.end() || ol == prim.attributes.end() || prim.indices < 0) {
    return InvalidMesh(what + ": the baked primitive lost its texture coordinates");
  }
  AccessorData nd, od, id;
  if (Status s = read_accessor(model, nu->second, what + " TEXCOORD_0", &nd); !s.ok()) return s;
  if (Status s = read_accessor(model, ol->second, what + " old TEXCOORD_0", &od); !s.ok()) return s;
  if (Status s = read_accessor(model, prim.indices, what + " indices", &id); !s.ok()) return s;
  if (nd.count != od.count || nd.components != 2 || od.components != 2) {
    return InvalidMesh(what + ": the old and new TEXCOORD sets do not match");
  }
  for (int c = 0; c + 2 < id.count; c += 3) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = id.get_uint(c + k, 0);
      if (v >= uint32_t(nd.count)) return InvalidMesh(what + ": index out of range");
      out->new_uv.push_back({nd.get(v, 0), nd.get(v, 1)});
      out->old_uv.push_back({od.get(v, 0), od.get(v, 1)});
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<Json> bake_textures(Asset::Impl* impl, const std::map<std::pair<int, int>, int>& moved,
                             const UnwrapOptions& options) {
  tinygltf::Model& model = impl->model;
  const int res = options.atlas.packing.resolution;
  Json notes = Json::array();
  std::set<std::string> note_set;
  auto note = [&](const std::string& n) {
    if (note_set.insert(n).second) notes.push_back(n);
  };

  // (mesh, old texture) -> its primitives (p -> old slot) and the slots that use it.
  struct Job {
    std::map<int, int> prims;
    std::set<std::string> slots;
    int new_texture = -1;
  };
  std::map<std::pair<int, int>, Job> jobs;
  for (const auto& [mp, old_slot] : moved) {
    const auto [m, p] = mp;
    const int mi = model.meshes[m].primitives[p].material;
    if (mi < 0 || mi >= int(model.materials.size())) continue;
    tinygltf::Material& mat = model.materials[mi];
    for (const Slot& s : baked_slots(&mat)) {
      if (*s.index < 0 || *s.tex_coord != old_slot) continue;
      if (*s.index >= int(model.textures.size())) {
        return InvalidMesh("material " + std::to_string(mi) + " " + s.name + ": texture " +
                           std::to_string(*s.index) + " does not exist");
      }
      if (s.extensions->count("KHR_texture_transform")) {
        return Unsupported("bake: material " + std::to_string(mi) + " " + s.name +
                           " uses KHR_texture_transform, which bake does not apply (unwrap with "
                           "overwrite alone, or without the transform)");
      }
      Job& job = jobs[{m, *s.index}];
      job.prims[p] = old_slot;
      job.slots.insert(s.name);
    }
    if (mat.normalTexture.index >= 0 && mat.normalTexture.texCoord == old_slot) {
      note("normalTexture of material " + std::to_string(mi) +
           " left on the old UV set (TEXCOORD_" + std::to_string(old_slot) +
           "): tangent-space normals are not re-expressed in the new layout");
    }
    bool ext_texture = false;
    for (auto& [name, ext] : mat.extensions) {
      tinygltf::Value copy = ext;
      each_extension_texture(&copy, [&](int*) { ext_texture = true; });
    }
    if (ext_texture) {
      note("textures inside material " + std::to_string(mi) +
           "'s extensions left on the old UV set");
    }
  }

  // The cost, before any image is decoded or allocated.
  const std::size_t per_image = std::size_t(res) * res * 4;
  if (!jobs.empty() && per_image * jobs.size() > options.max_bake_bytes) {
    return InvalidArgument(
        "options.packing.resolution: bake: " + std::to_string(jobs.size()) + " baked image(s) of " +
        std::to_string(res) + " x " + std::to_string(res) + " texels need " +
        std::to_string((per_image * jobs.size()) >> 20) + " MiB, over the limit of " +
        std::to_string(options.max_bake_bytes >> 20) + " MiB (lower packing.resolution)");
  }

  ProgressTicker ticker(options.progress, Stage::kBaking);
  if (!ticker.begin()) return Cancelled("cancelled while baking");
  uvimage::DecodeLimits limits;
  limits.max_side = options.max_image_side;
  limits.max_bytes = options.max_image_bytes;
  // One decoded input image at a time (the jobs of one image are mostly adjacent).
  int decoded_index = -1;
  uvimage::Image decoded;
  std::set<int> replaced;  // old textures
  Json baked = Json::array();
  const std::size_t images_before = model.images.size();
  for (auto& [key, job] : jobs) {
    const auto [m, tex] = key;
    const tinygltf::Texture old_texture = model.textures[tex];
    const int src = old_texture.source;
    if (src < 0 || src >= int(images_before)) {
      return Unsupported("bake: texture " + std::to_string(tex) +
                         " has no PNG or JPEG source (images of texture extensions are not baked)");
    }
    if (decoded_index != src) {
      decoded = uvimage::Image{};
      decoded_index = -1;
      StatusOr<std::string_view> bytes = image_bytes(*impl, src);
      if (!bytes.ok()) return bytes.status();
      StatusOr<uvimage::Image> image = uvimage::decode_image(*bytes, limits);
      if (!image.ok()) {
        return Status(image.status().code(),
                      "bake: image " + std::to_string(src) + ": " + image.status().message());
      }
      decoded = std::move(image).value();
      decoded_index = src;
    }
    uvimage::BakeOptions bo;
    bo.width = bo.height = res;
    bo.gutter = options.bake_gutter;
    tinygltf::Sampler sampler;
    if (old_texture.sampler >= 0 && old_texture.sampler < int(model.samplers.size())) {
      sampler = model.samplers[old_texture.sampler];
    }
    bo.wrap_s = uvimage::wrap_from_gl(sampler.wrapS);
    bo.wrap_t = uvimage::wrap_from_gl(sampler.wrapT);
    std::vector<uvimage::BakeTriangles> parts(job.prims.size());
    std::size_t k = 0;
    for (const auto& [p, old_slot] : job.prims) {
      if (Status s = primitive_layouts(model, m, p, old_slot, &parts[k++]); !s.ok()) return s;
    }
    StatusOr<uvimage::Image> out = uvimage::bake_texture(decoded, parts, bo, &ticker);
    if (!out.ok()) return out.status();
    const std::string png = uvimage::encode_png(*out, &ticker);
    if (ticker.cancelled()) return Cancelled("cancelled while baking");

    tinygltf::Image image;
    image.name =
        (model.images[src].name.empty() ? "image" + std::to_string(src) : model.images[src].name) +
        "_baked_mesh" + std::to_string(m);
    image.mimeType = "image/png";
    image.bufferView = add_buffer_view(&model, std::vector<uint8_t>(png.begin(), png.end()));
    model.images.push_back(image);
    impl->images.push_back(ImageSource{});  // kBufferView
    sampler.name.clear();
    sampler.wrapS = sampler.wrapT =
        TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;  // the atlas lies in [0,1]^2
    model.samplers.push_back(sampler);
    tinygltf::Texture texture;
    texture.name = old_texture.name;
    texture.source = static_cast<int>(model.images.size()) - 1;
    texture.sampler = static_cast<int>(model.samplers.size()) - 1;
    model.textures.push_back(texture);
    job.new_texture = static_cast<int>(model.textures.size()) - 1;
    replaced.insert(tex);
    Json slots = Json::array();
    for (const auto& s : job.slots) slots.push_back(s);
    baked.push_back({{"mesh", m},
                     {"old_texture", tex},
                     {"old_image", src},
                     {"slots", slots},
                     {"width", res},
                     {"height", res},
                     {"png_bytes", png.size()}});
  }

  // Materials: per (material, mesh) one that samples the new textures on TEXCOORD_0; in place
  // when every primitive using the material is a baked primitive of that mesh.
  std::map<int, std::set<int>> meshes_of;  // material -> meshes of its baked primitives
  std::map<int, bool> only_baked;          // material -> all its primitives are baked ones
  for (int m = 0; m < int(model.meshes.size()); ++m) {
    for (int p = 0; p < int(model.meshes[m].primitives.size()); ++p) {
      const int mi = model.meshes[m].primitives[p].material;
      if (mi < 0) continue;
      const bool b = moved.count({m, p}) > 0;
      if (b) meshes_of[mi].insert(m);
      if (!only_baked.count(mi)) only_baked[mi] = true;
      if (!b) only_baked[mi] = false;
    }
  }
  std::map<std::pair<int, int>, int> material_for;  // (material, mesh) -> material
  for (const auto& [mi, ms] : meshes_of) {
    const bool in_place = only_baked[mi] && ms.size() == 1;
    for (int m : ms) {
      int target = mi;
      if (!in_place) {
        model.materials.push_back(model.materials[mi]);
        target = static_cast<int>(model.materials.size()) - 1;
      }
      tinygltf::Material& mat = model.materials[target];
      for (const Slot& s : baked_slots(&mat)) {
        if (*s.index < 0) continue;
        auto it = jobs.find({m, *s.index});
        if (it == jobs.end() || it->second.new_texture < 0) continue;
        // Only when this slot was baked for this mesh's primitives' old slot.
        bool ours = false;
        for (const auto& [p, old_slot] : it->second.prims) ours |= *s.tex_coord == old_slot;
        if (!ours) continue;
        *s.index = it->second.new_texture;
        *s.tex_coord = 0;
      }
      material_for[{mi, m}] = target;
    }
  }
  for (const auto& [mp, old_slot] : moved) {
    tinygltf::Primitive& prim = model.meshes[mp.first].primitives[mp.second];
    auto it = material_for.find({prim.material, mp.first});
    if (prim.material >= 0 && it != material_for.end()) prim.material = it->second;
  }

  // Drop the replaced textures nothing references any more, then their images and samplers.
  std::vector<int> tex_refs(model.textures.size(), 0);
  each_material_texture(&model, [&](int* t) {
    if (*t >= 0 && *t < int(tex_refs.size())) ++tex_refs[*t];
  });
  std::vector<bool> keep_tex(model.textures.size(), true);
  for (int t : replaced) keep_tex[t] = tex_refs[t] > 0;
  std::vector<int> img_refs(model.images.size(), 0), smp_refs(model.samplers.size(), 0);
  for (std::size_t t = 0; t < model.textures.size(); ++t) {
    if (!keep_tex[t]) continue;
    each_texture_image(&model.textures[t], [&](int* i) {
      if (*i >= 0 && *i < int(img_refs.size())) ++img_refs[*i];
    });
    const int s = model.textures[t].sampler;
    if (s >= 0 && s < int(smp_refs.size())) ++smp_refs[s];
  }
  std::set<int> drop_img, drop_smp;
  for (int t : replaced) {
    if (keep_tex[t]) continue;
    const int i = model.textures[t].source, s = model.textures[t].sampler;
    if (i >= 0 && i < int(img_refs.size()) && img_refs[i] == 0) drop_img.insert(i);
    if (s >= 0 && s < int(smp_refs.size()) && smp_refs[s] == 0) drop_smp.insert(s);
  }
  auto compact = [](auto* items, const std::vector<bool>& keep) {
    std::vector<int> remap(keep.size(), -1);
    std::decay_t<decltype(*items)> kept;
    for (std::size_t i = 0; i < keep.size(); ++i) {
      if (!keep[i]) continue;
      remap[i] = static_cast<int>(kept.size());
      kept.push_back(std::move((*items)[i]));
    }
    *items = std::move(kept);
    return remap;
  };
  std::vector<bool> keep_img(model.images.size(), true), keep_smp(model.samplers.size(), true);
  for (int i : drop_img) keep_img[i] = false;
  for (int s : drop_smp) keep_smp[s] = false;
  const std::vector<int> tex_map = compact(&model.textures, keep_tex);
  const std::vector<int> img_map = compact(&model.images, keep_img);
  compact(&impl->images, keep_img);
  const std::vector<int> smp_map = compact(&model.samplers, keep_smp);
  each_material_texture(&model, [&](int* t) {
    if (*t >= 0 && *t < int(tex_map.size())) *t = tex_map[*t];
  });
  for (auto& t : model.textures) {
    each_texture_image(&t, [&](int* i) {
      if (*i >= 0 && *i < int(img_map.size())) *i = img_map[*i];
    });
    if (t.sampler >= 0 && t.sampler < int(smp_map.size())) t.sampler = smp_map[t.sampler];
  }
  for (Json& b : baked) {
    // The new texture of each entry, in the final numbering.
    const auto it = jobs.find({b["mesh"].get<int>(), b["old_texture"].get<int>()});
    b["texture"] = tex_map[it->second.new_texture];
  }

  Json out = {{"baked_textures", baked.size()},
              {"bake_resolution", res},
              {"dropped_images", drop_img.size()},
              {"images", baked},
              {"notes", notes}};
  return out;
}

}  // namespace unfold::gltf
