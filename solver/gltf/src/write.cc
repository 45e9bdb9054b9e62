// Writing: optional Draco encoding of every indexed triangle primitive, dropping the mesh
// accessors nothing references any more, packing every referenced buffer view into one buffer
// (4-byte aligned), and serializing as .glb (images moved into the buffer) or .gltf (.bin and
// images beside it, or data URIs with `embed`). tinygltf only turns the model into JSON text;
// buffers, images, the Draco extension JSON and the mesh extras are handled here.
#include <algorithm>
#include <cmath>
#include <limits>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "draco_codec.h"
#include "model.h"
#include "unfold/layout_defects.h"

namespace unfold::gltf {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
constexpr const char* kDraco = "KHR_draco_mesh_compression";

std::string base64(const std::vector<uint8_t>& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (in[i] << 16) | (in[i + 1] << 8) | in[i + 2];
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], k[v & 63]};
  }
  if (i + 1 == in.size()) {
    const uint32_t v = in[i] << 16;
    out += {k[v >> 18], k[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const uint32_t v = (in[i] << 16) | (in[i + 1] << 8);
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
  }
  return out;
}

std::string guess_mime(const tinygltf::Image& image, const std::vector<uint8_t>& b) {
  if (!image.mimeType.empty()) return image.mimeType;
  if (b.size() >= 4 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image/png";
  if (b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8) return "image/jpeg";
  if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0) {
    return "image/webp";
  }
  if (b.size() >= 12 && b[0] == 0xAB && b[1] == 'K' && b[2] == 'T' && b[3] == 'X') return "image/ktx2";
  return "application/octet-stream";
}

struct DracoPrimitive {
  int view;
  std::map<std::string, int> ids;
};

// Per glTF mesh: the texcoord quantization bits its Draco primitives use, where not the options'.
using TexcoordBits = std::map<int, int>;

Status encode_draco(tinygltf::Model* model, const WriteOptions& options, const TexcoordBits& texcoord_bits,
                    std::map<std::pair<int, int>, DracoPrimitive>* out) {
  DracoBits bits;
  bits.position = options.draco_position_bits;
  bits.texcoord = options.draco_texcoord_bits;
  bits.normal = options.draco_normal_bits;
  bits.color = options.draco_color_bits;
  bits.generic = options.draco_generic_bits;
  auto compressed = [&](const tinygltf::Primitive& prim) {
    return prim.mode == TINYGLTF_MODE_TRIANGLES && prim.indices >= 0 && prim.targets.empty() &&
           prim.attributes.count("POSITION") && model->accessors[prim.indices].count >= 3;
  };
  for (int m = 0; m < int(model->meshes.size()); ++m) {
    // One grid for all primitives of the mesh: a seam between two primitives that a chart
    // crosses stays closed in the decoded file.
    DracoGrids grids;
    double uv_hi = -std::numeric_limits<double>::infinity();  // the largest UV component
    for (const tinygltf::Primitive& prim : model->meshes[m].primitives) {
      if (!compressed(prim)) continue;
      for (const auto& [name, accessor] : prim.attributes) {
        const bool position = name == "POSITION", texcoord = name.rfind("TEXCOORD_", 0) == 0;
        if (!position && !texcoord) continue;
        AccessorData data;
        if (Status s = read_accessor(*model, accessor, "mesh " + std::to_string(m) + " " + name, &data); !s.ok()) return s;
        DracoGrid& grid = position ? grids.position : grids.texcoord;
        double v[3];
        for (int i = 0; i < data.count; ++i) {
          for (int c = 0; c < data.components && c < 3; ++c) v[c] = data.get(i, c);
          grid.include(v, position ? 3 : 2);
          if (texcoord) uv_hi = std::max({uv_hi, v[0], v[1]});
        }
      }
    }
    // UVs inside [0,1]^2 get the unit square as their grid: 0 and 1 are grid points, so that
    // a corner on the square's side (a disc fitted into it) is not rounded outside.
    DracoGrid& uvs = grids.texcoord;
    const bool unit_uvs = uvs.set && uvs.origin[0] >= 0 && uvs.origin[1] >= 0 && uv_hi <= 1;
    for (DracoGrid* g : {&grids.position, &grids.texcoord})
      if (!(g->range > 0) || !std::isfinite(g->range)) g->set = false;  // Draco's own then
      else g->range *= 1 + 0x1p-20f;  // the largest value inside the float range
    if (unit_uvs) uvs.origin[0] = uvs.origin[1] = 0, uvs.range = 1;
    for (int p = 0; p < int(model->meshes[m].primitives.size()); ++p) {
      tinygltf::Primitive& prim = model->meshes[m].primitives[p];
      if (!compressed(prim)) continue;  // stays uncompressed
      auto raised = texcoord_bits.find(m);
      bits.texcoord = raised != texcoord_bits.end() ? raised->second : options.draco_texcoord_bits;
      DracoEncoded enc;
      const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      if (Status s = encode_draco_primitive(*model, prim, bits, grids, what, &enc); !s.ok()) return s;
      const int view = add_buffer_view(model, std::move(enc.bytes));
      for (auto& [name, accessor] : prim.attributes) {
        tinygltf::Accessor a = model->accessors[accessor];
        a.bufferView = -1;
        a.byteOffset = 0;
        a.sparse = tinygltf::Accessor().sparse;
        a.count = static_cast<std::size_t>(enc.num_points);
        model->accessors.push_back(std::move(a));
        accessor = static_cast<int>(model->accessors.size()) - 1;
      }
      tinygltf::Accessor a = model->accessors[prim.indices];
      a.bufferView = -1;
      a.byteOffset = 0;
      a.sparse = tinygltf::Accessor().sparse;
      a.count = static_cast<std::size_t>(enc.num_indices);
      a.componentType = enc.num_points > 65535 ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT
                                               : TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
      a.minValues.clear();
      a.maxValues.clear();
      model->accessors.push_back(std::move(a));
      prim.indices = static_cast<int>(model->accessors.size()) - 1;
      (*out)[{m, p}] = {view, enc.attribute_ids};
    }
  }
  if (!out->empty()) {
    for (auto* list : {&model->extensionsUsed, &model->extensionsRequired}) {
      if (std::find(list->begin(), list->end(), kDraco) == list->end()) list->push_back(kDraco);
    }
  }
  return Status::Ok();
}

// Drops accessors that only mesh primitives used and that nothing references now.
void drop_orphaned_accessors(tinygltf::Model* model, const std::vector<bool>& mesh_accessor) {
  const std::size_t n = model->accessors.size();
  std::vector<bool> used(n, false);
  auto use = [&](int a) {
    if (a >= 0 && std::size_t(a) < n) used[a] = true;
  };
  for (const auto& mesh : model->meshes) {
    for (const auto& prim : mesh.primitives) {
      use(prim.indices);
      for (const auto& [k, a] : prim.attributes) use(a);
      for (const auto& t : prim.targets) {
        for (const auto& [k, a] : t) use(a);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const bool ours = i >= mesh_accessor.size() || mesh_accessor[i];
    if (!ours) used[i] = true;  // unknown extensions may reference it: keep
  }
  std::vector<int> remap(n, -1);
  std::vector<tinygltf::Accessor> kept;
  for (std::size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    remap[i] = static_cast<int>(kept.size());
    kept.push_back(std::move(model->accessors[i]));
  }
  model->accessors = std::move(kept);
  auto fix = [&](int* a) {
    if (*a >= 0 && std::size_t(*a) < n) *a = remap[*a];
  };
  for (auto& mesh : model->meshes) {
    for (auto& prim : mesh.primitives) {
      fix(&prim.indices);
      for (auto& [k, a] : prim.attributes) fix(&a);
      for (auto& t : prim.targets) {
        for (auto& [k, a] : t) fix(&a);
      }
    }
  }
  for (auto& skin : model->skins) fix(&skin.inverseBindMatrices);
  for (auto& anim : model->animations) {
    for (auto& s : anim.samplers) {
      fix(&s.input);
      fix(&s.output);
    }
  }
  for (auto& node : model->nodes) {
    auto it = node.extensions.find("EXT_mesh_gpu_instancing");
    if (it == node.extensions.end() || !it->second.Has("attributes")) continue;
    tinygltf::Value::Object ext = it->second.Get<tinygltf::Value::Object>();
    tinygltf::Value::Object attrs = ext["attributes"].Get<tinygltf::Value::Object>();
    for (auto& [k, v] : attrs) {
      if (v.IsInt()) {
        int a = v.Get<int>();
        fix(&a);
        v = tinygltf::Value(a);
      }
    }
    ext["attributes"] = tinygltf::Value(std::move(attrs));
    it->second = tinygltf::Value(std::move(ext));
  }
}

// Packs every referenced buffer view into one buffer; returns its bytes.
Status pack_buffer(tinygltf::Model* model, std::map<std::pair<int, int>, DracoPrimitive>* draco,
                   std::vector<uint8_t>* bin) {
  const std::size_t n = model->bufferViews.size();
  std::vector<bool> used(n, false);
  auto use = [&](int v) {
    if (v >= 0 && std::size_t(v) < n) used[v] = true;
  };
  for (const auto& a : model->accessors) {
    use(a.bufferView);
    if (a.sparse.isSparse) {
      use(a.sparse.indices.bufferView);
      use(a.sparse.values.bufferView);
    }
  }
  for (const auto& image : model->images) use(image.bufferView);
  for (const auto& [mp, d] : *draco) use(d.view);

  std::vector<int> remap(n, -1);
  std::vector<tinygltf::BufferView> views;
  bin->clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    tinygltf::BufferView view = model->bufferViews[i];
    if (view.buffer < 0 || view.buffer >= int(model->buffers.size()) ||
        uint64_t{view.byteOffset} + view.byteLength > model->buffers[view.buffer].data.size()) {
      return InvalidMesh("bufferView " + std::to_string(i) + " lies outside its buffer");
    }
    bin->resize((bin->size() + 3) / 4 * 4, 0);
    const auto& src = model->buffers[view.buffer].data;
    const std::size_t at = bin->size();
    bin->insert(bin->end(), src.begin() + view.byteOffset,
                src.begin() + view.byteOffset + view.byteLength);
    view.buffer = 0;
    view.byteOffset = at;
    remap[i] = static_cast<int>(views.size());
    views.push_back(std::move(view));
  }
  bin->resize((bin->size() + 3) / 4 * 4, 0);
  model->bufferViews = std::move(views);
  auto fix = [&](int* v) {
    if (*v >= 0 && std::size_t(*v) < n) *v = remap[*v];
  };
  for (auto& a : model->accessors) {
    fix(&a.bufferView);
    if (a.sparse.isSparse) {
      fix(&a.sparse.indices.bufferView);
      fix(&a.sparse.values.bufferView);
    }
  }
  for (auto& image : model->images) fix(&image.bufferView);
  for (auto& [mp, d] : *draco) fix(&d.view);

  tinygltf::Buffer buffer;
  if (!model->buffers.empty()) buffer.name = model->buffers[0].name;
  model->buffers.clear();
  if (!bin->empty()) model->buffers.push_back(std::move(buffer));
  return Status::Ok();
}

bool no_image_write(const std::string*, const std::string*, const tinygltf::Image*, bool,
                    std::string*, void*) {
  return false;  // keep image.uri as it is
}

Status write_file(const fs::path& path, const char* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  out.close();
  if (!out) return IoError("cannot write '" + path.string() + "': " + std::strerror(errno));
  return Status::Ok();
}

}  // namespace

int add_buffer_view(tinygltf::Model* model, std::vector<uint8_t> bytes, int target) {
  tinygltf::Buffer buffer;
  buffer.data = std::move(bytes);
  model->buffers.push_back(std::move(buffer));
  tinygltf::BufferView view;
  view.buffer = static_cast<int>(model->buffers.size()) - 1;
  view.byteLength = model->buffers.back().data.size();
  view.target = target;
  model->bufferViews.push_back(std::move(view));
  return static_cast<int>(model->bufferViews.size()) - 1;
}

namespace {

// An asset serialized: the .glb or .gltf bytes, the .bin to write beside a .gltf (empty when
// none or embedded), and the external images to copy beside it (paths relative to it).
struct Serialized {
  std::string main;
  std::vector<uint8_t> bin;
  std::vector<std::pair<fs::path, const std::vector<uint8_t>*>> image_files;
};

// The per-mesh choices of checked_plan(): texcoord bits and the stats text for extras.unfold.
struct WritePlan {
  TexcoordBits texcoord_bits;
  std::map<int, std::string> mesh_extras;  // replaces Asset::Impl::mesh_extras[m]
};

Status serialize(const Asset& asset, bool glb, bool embed, const std::string& stem,
                 const std::string& what, const WriteOptions& options, const WritePlan& plan,
                 Serialized* out) {
  const Asset::Impl& impl = asset.impl();
  tinygltf::Model model = impl.model;

  const bool draco = options.draco == DracoOutput::kOn ||
                     (options.draco == DracoOutput::kAuto && impl.had_draco);
  std::map<std::pair<int, int>, DracoPrimitive> draco_prims;
  if (draco) {
    if (Status s = encode_draco(&model, options, plan.texcoord_bits, &draco_prims); !s.ok()) return s;
  }
  drop_orphaned_accessors(&model, impl.mesh_accessor);

  // Images: into the buffer (GLB), data URIs (embed, or data URIs before), or files beside.
  for (std::size_t i = 0; i < model.images.size() && i < impl.images.size(); ++i) {
    tinygltf::Image& image = model.images[i];
    const ImageSource& src = impl.images[i];
    if (src.origin == ImageOrigin::kBufferView) continue;
    if (glb) {
      image.mimeType = guess_mime(image, src.bytes);
      image.bufferView = add_buffer_view(&model, src.bytes);
      image.uri.clear();
    } else if (embed || src.origin == ImageOrigin::kDataUri) {
      image.uri = "data:" + guess_mime(image, src.bytes) + ";base64," + base64(src.bytes);
    } else {
      fs::path rel = fs::path(percent_decode(src.uri)).lexically_normal();
      if (rel.is_absolute() || rel.empty() || *rel.begin() == "..") {
        rel = rel.filename();
        image.uri = rel.string();
      }
      out->image_files.emplace_back(rel, &src.bytes);
    }
  }

  std::vector<uint8_t> bin;
  if (Status s = pack_buffer(&model, &draco_prims, &bin); !s.ok()) return s;
  for (const auto& [mp, d] : draco_prims) {
    tinygltf::Value::Object attrs;
    for (const auto& [name, id] : d.ids) attrs[name] = tinygltf::Value(id);
    tinygltf::Value::Object e;
    e["bufferView"] = tinygltf::Value(d.view);
    e["attributes"] = tinygltf::Value(std::move(attrs));
    model.meshes[mp.first].primitives[mp.second].extensions[kDraco] = tinygltf::Value(std::move(e));
  }

  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(no_image_write, nullptr);
  std::ostringstream text;
  if (!writer.WriteGltfSceneToStream(&model, text, /*prettyPrint=*/!glb, /*writeBinary=*/false)) {
    return IoError(what + ": glTF serialization failed");
  }
  Json doc = Json::parse(text.str(), nullptr, false);
  if (!doc.is_object()) return IoError(what + ": glTF serialization produced invalid JSON");
  if (!bin.empty()) {
    Json& buffer = doc["buffers"][0];
    buffer["byteLength"] = bin.size();
    if (glb) {
      buffer.erase("uri");
    } else if (embed) {
      buffer["uri"] = "data:application/octet-stream;base64," + base64(bin);
    } else {
      buffer["uri"] = stem + ".bin";
    }
  }
  for (std::size_t m = 0; m < impl.mesh_extras.size() && m < doc["meshes"].size(); ++m) {
    if (impl.mesh_extras[m].empty()) continue;
    Json& mesh = doc["meshes"][m];
    if (!mesh.contains("extras")) mesh["extras"] = Json::object();
    auto planned = plan.mesh_extras.find(static_cast<int>(m));
    if (mesh["extras"].is_object())
      mesh["extras"]["unfold"] = Json::parse(planned != plan.mesh_extras.end() ? planned->second : impl.mesh_extras[m]);
  }
  std::string json = doc.dump(glb ? -1 : 2, ' ', false, Json::error_handler_t::replace);

  if (glb) {
    while (json.size() % 4) json += ' ';
    const uint32_t total = 12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size());
    std::string& o = out->main;
    o.clear();
    auto u32 = [&o](uint32_t v) { o.append(reinterpret_cast<const char*>(&v), 4); };
    u32(0x46546C67);
    u32(2);
    u32(total);
    u32(static_cast<uint32_t>(json.size()));
    u32(0x4E4F534A);
    o += json;
    if (!bin.empty()) {
      u32(static_cast<uint32_t>(bin.size()));
      u32(0x004E4942);
      o.append(reinterpret_cast<const char*>(bin.data()), bin.size());
    }
    return Status::Ok();
  }
  out->main = json + "\n";
  if (!embed) out->bin = std::move(bin);
  return Status::Ok();
}

// Draco quantizes texture coordinates to a grid of 2^bits steps: a sliver thinner than a step
// flips, a corner nearer than a step to another triangle lands inside it. The asset is encoded,
// decoded as a reader would, and measured (stored_layouts, measure_layout_defects) against its
// float UVs; a mesh whose decoded layout has more flipped or overlapping faces gets 2 more bits,
// up to 30 (Draco's limit), and the faces so fixed are counted. The stats in extras.unfold then
// describe the decoded UVs. Without Draco the float UVs are what the file holds: nothing to do.
constexpr int kMaxDracoBits = 30;

StatusOr<WritePlan> checked_plan(const Asset& asset, const WriteOptions& options, WriteReport* report) {
  WritePlan plan;
  const Asset::Impl& impl = asset.impl();
  StatusOr<std::vector<StoredLayout>> stored = stored_layouts(asset);
  if (!stored.ok()) return stored.status();
  std::map<int, LayoutDefects> as_float;
  for (const StoredLayout& l : *stored) as_float[l.mesh] = measure_layout_defects(l.mesh_data, l.uv);
  std::map<int, LayoutDefects> as_written = as_float;
  std::map<int, int> fixes;
  const bool draco = options.draco == DracoOutput::kOn || (options.draco == DracoOutput::kAuto && impl.had_draco);
  while (draco && !as_float.empty()) {
    Serialized trial;
    if (Status s = serialize(asset, true, true, "check", "Draco check", options, plan, &trial); !s.ok()) return s;
    StatusOr<Asset> back = read_asset_from_memory(trial.main, std::string());
    if (!back.ok()) return back.status();
    StatusOr<std::vector<StoredLayout>> decoded = stored_layouts(*back);
    if (!decoded.ok()) return decoded.status();
    bool raised = false;
    for (const StoredLayout& l : *decoded) {
      const LayoutDefects d = measure_layout_defects(l.mesh_data, l.uv);
      as_written[l.mesh] = d;
      const LayoutDefects& f = as_float[l.mesh];
      const int worse = std::max(0, d.flipped_faces - f.flipped_faces) + std::max(0, d.overlapping_faces - f.overlapping_faces);
      int& bits = plan.texcoord_bits.emplace(l.mesh, options.draco_texcoord_bits).first->second;
      if (worse > 0 && bits < kMaxDracoBits) {
        bits = std::min(kMaxDracoBits, bits + 2);
        fixes[l.mesh] += worse;
        raised = true;
      }
    }
    if (!raised) break;
  }
  for (const auto& [m, d] : as_written) {
    Json extras = Json::parse(impl.mesh_extras[m], nullptr, false);
    if (!extras.is_object() || !extras.contains("stats")) continue;
    Json& stats = extras["stats"];
    stats["flipped_faces"] = d.flipped_faces;
    stats["overlapping_faces"] = d.overlapping_faces;
    stats["quantization_fixes"] = stats.value("quantization_fixes", 0) + fixes[m];
    MeshWriteReport r;
    r.flipped_faces = d.flipped_faces;
    r.overlapping_faces = d.overlapping_faces;
    r.quantization_fixes = fixes[m];
    if (draco) {
      r.draco_texcoord_bits = plan.texcoord_bits.count(m) ? plan.texcoord_bits.at(m) : options.draco_texcoord_bits;
      stats["draco_texcoord_bits"] = r.draco_texcoord_bits;
    }
    if (report) report->meshes[m] = r;
    plan.mesh_extras[m] = extras.dump(-1, ' ', false, Json::error_handler_t::replace);
  }
  return plan;
}

}  // namespace

Status write_asset(const Asset& asset, const std::string& path, const WriteOptions& options, WriteReport* report) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".glb" && ext != ".gltf") {
    return InvalidArgument("'" + path + "': expected a .gltf or .glb file name");
  }
  const bool glb = ext == ".glb";
  StatusOr<WritePlan> plan = checked_plan(asset, options, report);
  if (!plan.ok()) return plan.status();
  Serialized out;
  if (Status s = serialize(asset, glb, options.embed, fs::path(path).stem().string(),
                           "'" + path + "'", options, *plan, &out);
      !s.ok()) {
    return s;
  }
  if (Status s = write_file(path, out.main.data(), out.main.size()); !s.ok()) return s;
  const fs::path out_dir = fs::path(path).parent_path();
  if (!out.bin.empty()) {
    const fs::path bin_path = out_dir / (fs::path(path).stem().string() + ".bin");
    if (Status s = write_file(bin_path, reinterpret_cast<const char*>(out.bin.data()),
                              out.bin.size());
        !s.ok()) {
      return s;
    }
  }
  for (const auto& [rel, bytes] : out.image_files) {
    const fs::path file = out_dir / rel;
    std::error_code ec;
    if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
    if (Status s = write_file(file, reinterpret_cast<const char*>(bytes->data()), bytes->size());
        !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

StatusOr<std::string> write_asset_to_memory(const Asset& asset, bool glb,
                                            const WriteOptions& options, WriteReport* report) {
  StatusOr<WritePlan> plan = checked_plan(asset, options, report);
  if (!plan.ok()) return plan.status();
  Serialized out;
  if (Status s = serialize(asset, glb, /*embed=*/true, "asset", glb ? "GLB" : "glTF", options, *plan,
                           &out);
      !s.ok()) {
    return s;
  }
  return std::move(out.main);
}

}  // namespace unfold::gltf
