// Reading: container checks (GLB header and chunks, glTF 2.0 §4.4), JSON limits, tinygltf's
// parser, image bytes, Draco decoding, and a validation pass over every accessor and primitive
// so that the later stages only see in-range data.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "draco_codec.h"
#include "unfold/json/bounded_json.h"
#include "meshopt_codec.h"
#include "model.h"

namespace unfold::gltf {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;

uint32_t read_u32(const std::string& bytes, std::size_t at) {
  uint32_t v;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;
}

// Checks the GLB container; *json gets the JSON chunk.
Status check_glb(const std::string& bytes, std::string* json, bool* has_bin) {
  if (bytes.size() < 12) return InvalidMesh("GLB: truncated header (" + std::to_string(bytes.size()) + " bytes)");
  const uint32_t version = read_u32(bytes, 4);
  if (version != 2) {
    return Unsupported("GLB version " + std::to_string(version) + " (only glTF 2.0 is supported)");
  }
  const uint32_t length = read_u32(bytes, 8);
  if (length != bytes.size()) {
    return InvalidMesh("GLB: header says " + std::to_string(length) + " bytes, the file has " +
                       std::to_string(bytes.size()) + (length > bytes.size() ? " (truncated)" : ""));
  }
  if (bytes.size() < 20) return InvalidMesh("GLB: no JSON chunk");
  const uint32_t json_length = read_u32(bytes, 12);
  if (read_u32(bytes, 16) != kChunkJson) return InvalidMesh("GLB: the first chunk is not JSON");
  if (uint64_t{20} + json_length > bytes.size()) {
    return InvalidMesh("GLB: JSON chunk length " + std::to_string(json_length) +
                       " runs past the end of the file");
  }
  *json = bytes.substr(20, json_length);
  uint64_t at = (uint64_t{20} + json_length + 3) / 4 * 4;
  *has_bin = false;
  if (at + 8 <= bytes.size()) {
    const uint32_t bin_length = read_u32(bytes, at);
    const uint32_t type = read_u32(bytes, at + 4);
    if (type == kChunkBin) {
      if (at + 8 + bin_length > bytes.size()) {
        return InvalidMesh("GLB: BIN chunk length " + std::to_string(bin_length) +
                           " runs past the end of the file");
      }
      *has_bin = true;
    }
  } else if (at != bytes.size() && at < bytes.size()) {
    return InvalidMesh("GLB: trailing bytes after the JSON chunk");
  }
  return Status::Ok();
}

Status check_json(const std::string& text, const ReadLimits& limits, Json* out) {
  // Nesting bounded before any tree is built (bounded_json.h): a deeply nested "JSON bomb"
  // costs a linear scan, never a recursion per level.
  if (Status s = check_json_depth(text, limits.max_json_depth, "JSON"); !s.ok()) {
    return InvalidMesh(s.message());
  }
  Json doc;
  try {
    doc = Json::parse(text);
  } catch (const Json::exception& e) {
    return InvalidMesh(std::string("invalid JSON: ") + e.what());
  }
  if (!doc.is_object()) return InvalidMesh("the JSON document is not an object");
  auto asset = doc.find("asset");
  if (asset == doc.end() || !asset->is_object() || !asset->contains("version") ||
      !(*asset)["version"].is_string()) {
    return InvalidMesh("asset.version is missing");
  }
  const std::string version = (*asset)["version"].get<std::string>();
  if (version.rfind("2.", 0) != 0) {
    return Unsupported("glTF " + version + " (only glTF 2.0 is supported)");
  }
  *out = std::move(doc);
  return Status::Ok();
}

// Rewrites what tinygltf would refuse although it is valid glTF: the "indices" of every Draco
// primitive (an accessor without a bufferView) move into its extension object
// (kDracoIndicesKey); an EXT_meshopt_compression fallback buffer (no data) gets one placeholder
// byte, its byteLength kept in the extension (kMeshoptLengthKey).
bool rewrite_for_tinygltf(Json* doc) {
  bool changed = false;
  auto buffers = doc->find("buffers");
  if (buffers != doc->end() && buffers->is_array()) {
    for (Json& b : *buffers) {
      if (!b.is_object() || b.contains("uri") || !b.contains("extensions") ||
          !b["extensions"].is_object() || !b["extensions"].contains("EXT_meshopt_compression") ||
          !b["extensions"]["EXT_meshopt_compression"].is_object()) {
        continue;
      }
      b["extensions"]["EXT_meshopt_compression"][kMeshoptLengthKey] = b.value("byteLength", 0);
      b["byteLength"] = 1;
      b["uri"] = "data:application/octet-stream;base64,AA==";
      changed = true;
    }
  }
  auto meshes = doc->find("meshes");
  if (meshes == doc->end() || !meshes->is_array()) return false;
  for (Json& mesh : *meshes) {
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
    for (Json& prim : mesh["primitives"]) {
      if (!prim.is_object() || !prim.contains("indices") || !prim.contains("extensions")) continue;
      Json& ext = prim["extensions"];
      if (!ext.is_object() || !ext.contains("KHR_draco_mesh_compression") ||
          !ext["KHR_draco_mesh_compression"].is_object()) {
        continue;
      }
      ext["KHR_draco_mesh_compression"][kDracoIndicesKey] = prim["indices"];
      prim.erase("indices");
      changed = true;
    }
  }
  return changed;
}

// Image loader for tinygltf: keeps the encoded bytes of data-URI images (buffer-view images
// stay where they are). Never decodes.
bool keep_image_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  if (image->bufferView < 0 && bytes != nullptr && size > 0) {
    image->image.assign(bytes, bytes + size);
  }
  return true;
}

bool read_bytes(const fs::path& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return false;
  *out = s.str();
  return true;
}

// Extensions that may be required without changing how geometry is read (we keep them as is).
bool can_pass_required(const std::string& name) {
  static const std::set<std::string> kOk = {
      "KHR_draco_mesh_compression", "KHR_mesh_quantization", "KHR_texture_transform",
      "EXT_meshopt_compression",
      "KHR_texture_basisu",         "EXT_texture_webp",      "KHR_materials_unlit",
      "KHR_lights_punctual",        "EXT_mesh_gpu_instancing", "KHR_materials_variants"};
  return kOk.count(name) > 0 || name.rfind("KHR_materials_", 0) == 0;
}

bool is_triangle_mode(int mode) {
  return mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
         mode == TINYGLTF_MODE_TRIANGLE_FAN;
}

// Every accessor in range; every primitive's attributes with one count, its indices below that
// count, and finite positions.
Status validate(const tinygltf::Model& model) {
  for (std::size_t i = 0; i < model.accessors.size(); ++i) {
    AccessorData d;
    if (Status s = read_accessor(model, int(i), "accessor " + std::to_string(i), &d); !s.ok()) {
      return s;
    }
  }
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    for (std::size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) {
        if (is_triangle_mode(prim.mode)) return InvalidMesh(what + ": no POSITION attribute");
        continue;
      }
      AccessorData positions;
      if (Status s = read_accessor(model, pos->second, what + " POSITION", &positions); !s.ok()) {
        return s;
      }
      if (positions.components != 3) return InvalidMesh(what + ": POSITION is not VEC3");
      for (int v = 0; v < positions.count; ++v) {
        for (int c = 0; c < 3; ++c) {
          if (!std::isfinite(positions.get(v, c))) {
            return InvalidMesh(what + ": POSITION " + std::to_string(v) + " is not finite");
          }
        }
      }
      for (const auto& [name, accessor] : prim.attributes) {
        if (accessor < 0 || accessor >= int(model.accessors.size())) {
          return InvalidMesh(what + ": " + name + " accessor does not exist");
        }
        if (model.accessors[accessor].count != std::size_t(positions.count)) {
          return InvalidMesh(what + ": " + name + " has " +
                             std::to_string(model.accessors[accessor].count) +
                             " elements, POSITION has " + std::to_string(positions.count));
        }
      }
      for (const auto& target : prim.targets) {
        for (const auto& [name, accessor] : target) {
          if (accessor < 0 || accessor >= int(model.accessors.size()) ||
              model.accessors[accessor].count != std::size_t(positions.count)) {
            return InvalidMesh(what + ": morph target " + name + " does not match POSITION");
          }
        }
      }
      if (prim.indices >= 0) {
        AccessorData indices;
        if (Status s = read_accessor(model, prim.indices, what + " indices", &indices); !s.ok()) {
          return s;
        }
        if (indices.components != 1 ||
            (indices.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
             indices.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
             indices.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
          return InvalidMesh(what + ": indices must be unsigned integer scalars");
        }
        for (int i = 0; i < indices.count; ++i) {
          if (indices.get_uint(i, 0) >= uint32_t(positions.count)) {
            return InvalidMesh(what + ": index " + std::to_string(indices.get_uint(i, 0)) +
                               " (at " + std::to_string(i) + ") is past the vertex count " +
                               std::to_string(positions.count));
          }
        }
      }
    }
  }
  return Status::Ok();
}

// An in-memory external file by its (percent-decoded) URI: the exact name, else the only file
// of that base name (an HTTP client's multipart parts often carry only base names).
const std::string* find_in_memory(const FileMap& files, const std::string& uri) {
  auto it = files.find(uri);
  if (it != files.end()) return &it->second;
  const std::string base = fs::path(uri).filename().string();
  const std::string* found = nullptr;
  for (const auto& [name, data] : files) {
    if (fs::path(name).filename().string() != base) continue;
    if (found != nullptr) return nullptr;  // ambiguous
    found = &data;
  }
  return found;
}

// `files` (may be null): external files from memory instead of base_dir.
StatusOr<Asset> load(const std::string& bytes, const std::string& base_dir, const FileMap* files,
                     const ReadLimits& limits) {
  if (bytes.size() > limits.max_file_bytes) {
    return InvalidMesh("file is larger than " + std::to_string(limits.max_file_bytes) + " bytes");
  }
  const bool binary = bytes.size() >= 4 && read_u32(bytes, 0) == kGlbMagic;
  std::string json_text;
  bool has_bin = false;
  if (binary) {
    if (Status s = check_glb(bytes, &json_text, &has_bin); !s.ok()) return s;
  } else {
    json_text = bytes;
  }
  Json doc;
  if (Status s = check_json(json_text, limits, &doc); !s.ok()) return s;
  // Valid glTF that tinygltf refuses (Draco indices, meshopt fallback buffers) is rewritten.
  std::string rewritten;
  if (rewrite_for_tinygltf(&doc)) {
    const std::string new_json = doc.dump();
    if (binary) {
      const uint64_t bin_at = (uint64_t{20} + json_text.size() + 3) / 4 * 4;
      std::string padded = new_json;
      while (padded.size() % 4) padded += ' ';
      std::string rest = bin_at < bytes.size() ? bytes.substr(bin_at) : std::string();
      const uint32_t total = static_cast<uint32_t>(20 + padded.size() + rest.size());
      const uint32_t header[5] = {kGlbMagic, 2, total, static_cast<uint32_t>(padded.size()),
                                  kChunkJson};
      rewritten.assign(reinterpret_cast<const char*>(header), sizeof header);
      rewritten += padded;
      rewritten += rest;
    } else {
      rewritten = new_json;
    }
  }
  const std::string& input = rewritten.empty() ? bytes : rewritten;

  auto impl = std::make_unique<Asset::Impl>();
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_image_bytes, nullptr);
  if (files != nullptr) {
    // External buffers from memory, by URI.
    tinygltf::FsCallbacks fs{};
    fs.user_data = const_cast<FileMap*>(files);
    fs.FileExists = [](const std::string& p, void* user) {
      return find_in_memory(*static_cast<const FileMap*>(user), p) != nullptr;
    };
    fs.ExpandFilePath = [](const std::string& p, void*) { return p; };
    fs.ReadWholeFile = [](std::vector<unsigned char>* out, std::string* err, const std::string& p,
                          void* user) {
      const std::string* data = find_in_memory(*static_cast<const FileMap*>(user), p);
      if (data == nullptr) {
        if (err) *err += "external file '" + p + "' was not sent\n";
        return false;
      }
      out->assign(data->begin(), data->end());
      return true;
    };
    fs.WriteWholeFile = [](std::string*, const std::string&, const std::vector<unsigned char>&,
                           void*) { return false; };
    loader.SetFsCallbacks(fs);
  } else if (base_dir.empty()) {
    // No file system: external buffers and images are refused.
    tinygltf::FsCallbacks fs{};
    fs.FileExists = [](const std::string&, void*) { return false; };
    fs.ExpandFilePath = [](const std::string& p, void*) { return p; };
    fs.ReadWholeFile = [](std::vector<unsigned char>*, std::string* err, const std::string& p,
                          void*) {
      if (err) *err += "external file '" + p + "' refused\n";
      return false;
    };
    fs.WriteWholeFile = [](std::string*, const std::string&, const std::vector<unsigned char>&,
                           void*) { return false; };
    loader.SetFsCallbacks(fs);
  }
  std::string err, warn;
  const bool ok =
      binary ? loader.LoadBinaryFromMemory(&impl->model, &err, &warn,
                                           reinterpret_cast<const unsigned char*>(input.data()),
                                           static_cast<unsigned int>(input.size()), base_dir)
             : loader.LoadASCIIFromString(&impl->model, &err, &warn, input.data(),
                                          static_cast<unsigned int>(input.size()), base_dir);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return InvalidMesh(err.empty() ? "glTF could not be parsed" : err);
  }
  tinygltf::Model& model = impl->model;
  (void)has_bin;

  for (const std::string& name : model.extensionsRequired) {
    if (!can_pass_required(name)) {
      return Unsupported("required extension " + name + " is not supported");
    }
  }

  // Images: keep their encoded bytes; a missing external image is an error.
  impl->images.resize(model.images.size());
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    tinygltf::Image& image = model.images[i];
    ImageSource& src = impl->images[i];
    if (image.bufferView >= 0) {
      src.origin = ImageOrigin::kBufferView;
      if (image.bufferView >= int(model.bufferViews.size())) {
        return InvalidMesh("image " + std::to_string(i) + ": bufferView does not exist");
      }
    } else if (!image.uri.empty()) {
      src.origin = ImageOrigin::kExternal;
      src.uri = image.uri;
      std::string data;
      if (files != nullptr) {
        const std::string* found = find_in_memory(*files, percent_decode(image.uri));
        if (found == nullptr) {
          return InvalidMesh("image " + std::to_string(i) + ": external file '" + image.uri +
                             "' was not sent");
        }
        data = *found;
      } else {
        const fs::path path = fs::path(base_dir) / percent_decode(image.uri);
        if (base_dir.empty() || !read_bytes(path, &data)) {
          return IoError("image " + std::to_string(i) + ": cannot read '" + image.uri + "'");
        }
      }
      src.bytes.assign(data.begin(), data.end());
    } else {
      src.origin = ImageOrigin::kDataUri;
      src.bytes = std::move(image.image);
      if (src.bytes.empty()) return InvalidMesh("image " + std::to_string(i) + " has no data");
    }
    image.image.clear();
  }

  bool meshopt = false;
  if (Status s = decode_meshopt_views(&model, &meshopt); !s.ok()) return s;
  bool draco = false;
  if (Status s = decode_draco_primitives(&model, &draco); !s.ok()) return s;
  impl->had_draco = draco;
  if (Status s = validate(model); !s.ok()) return s;

  impl->mesh_accessor.assign(model.accessors.size(), false);
  for (const auto& mesh : model.meshes) {
    for (const auto& prim : mesh.primitives) {
      if (prim.indices >= 0) impl->mesh_accessor[prim.indices] = true;
      for (const auto& [name, a] : prim.attributes) impl->mesh_accessor[a] = true;
      for (const auto& target : prim.targets) {
        for (const auto& [name, a] : target) impl->mesh_accessor[a] = true;
      }
    }
  }
  impl->mesh_extras.resize(model.meshes.size());
  return Asset(std::move(impl));
}

}  // namespace

std::string percent_decode(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

Asset::Asset(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Asset::Asset(Asset&&) noexcept = default;
Asset& Asset::operator=(Asset&&) noexcept = default;
Asset::~Asset() = default;
bool Asset::had_draco() const { return impl_->had_draco; }
int Asset::num_meshes() const { return static_cast<int>(impl_->model.meshes.size()); }

std::size_t Asset::num_triangles() const {
  const tinygltf::Model& model = impl_->model;
  std::size_t n = 0;
  for (const auto& mesh : model.meshes) {
    for (const auto& prim : mesh.primitives) {
      if (!is_triangle_mode(prim.mode)) continue;
      std::size_t count = 0;
      if (prim.indices >= 0 && prim.indices < int(model.accessors.size())) {
        count = model.accessors[prim.indices].count;
      } else if (auto it = prim.attributes.find("POSITION"); it != prim.attributes.end() &&
                                                             it->second >= 0 &&
                                                             it->second < int(model.accessors.size())) {
        count = model.accessors[it->second].count;
      }
      n += prim.mode == TINYGLTF_MODE_TRIANGLES ? count / 3 : (count >= 3 ? count - 2 : 0);
    }
  }
  return n;
}

std::size_t Asset::num_vertices() const {
  const tinygltf::Model& model = impl_->model;
  std::size_t n = 0;
  for (const auto& mesh : model.meshes) {
    for (const auto& prim : mesh.primitives) {
      auto it = prim.attributes.find("POSITION");
      if (it != prim.attributes.end() && it->second >= 0 && it->second < int(model.accessors.size()))
        n += model.accessors[it->second].count;
    }
  }
  return n;
}

bool is_gltf_path(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".gltf" || ext == ".glb";
}

StatusOr<Asset> read_asset(const std::string& path, const ReadLimits& limits) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return IoError("cannot open '" + path + "': " + ec.message());
  if (size > limits.max_file_bytes) {
    return InvalidMesh("file is larger than " + std::to_string(limits.max_file_bytes) + " bytes");
  }
  std::string bytes;
  if (!read_bytes(path, &bytes)) return IoError("cannot read '" + path + "'");
  std::string dir = fs::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  return load(bytes, dir, nullptr, limits);
}

StatusOr<DeclaredCounts> probe_asset(const std::string& bytes, const ReadLimits& limits) {
  // The same checks, in the same order and words, as load().
  if (bytes.size() > limits.max_file_bytes) {
    return InvalidMesh("file is larger than " + std::to_string(limits.max_file_bytes) + " bytes");
  }
  std::string text;
  const bool glb = bytes.size() >= 4 && read_u32(bytes, 0) == kGlbMagic;
  if (glb) {
    bool has_bin = false;
    if (Status s = check_glb(bytes, &text, &has_bin); !s.ok()) return s;
  }
  Json doc;
  if (Status s = check_json(glb ? text : bytes, limits, &doc); !s.ok()) return s;
  auto count_of = [&](const Json& index) -> std::uint64_t {
    const Json& accessors = doc.contains("accessors") ? doc["accessors"] : Json();
    if (!index.is_number_unsigned() || !accessors.is_array() ||
        index.get<std::uint64_t>() >= accessors.size()) {
      return 0;
    }
    const Json& a = accessors[index.get<std::size_t>()];
    return a.is_object() && a.contains("count") && a["count"].is_number_unsigned()
               ? a["count"].get<std::uint64_t>()
               : 0;
  };
  DeclaredCounts counts;
  const Json meshes = doc.contains("meshes") ? doc["meshes"] : Json();
  if (!meshes.is_array()) return counts;
  for (const Json& mesh : meshes) {
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
    for (const Json& p : mesh["primitives"]) {
      if (!p.is_object() || !p.contains("attributes") || !p["attributes"].is_object()) continue;
      const std::uint64_t mode = p.contains("mode") && p["mode"].is_number_unsigned()
                                     ? p["mode"].get<std::uint64_t>()
                                     : 4;
      if (mode < 4 || mode > 6) continue;  // points and lines get no UVs
      const Json& attributes = p["attributes"];
      const std::uint64_t vertices =
          attributes.contains("POSITION") ? count_of(attributes["POSITION"]) : 0;
      const std::uint64_t corners = p.contains("indices") ? count_of(p["indices"]) : vertices;
      const std::uint64_t triangles = mode == 4 ? corners / 3 : (corners >= 2 ? corners - 2 : 0);
      // Saturating sums: a declared count is a claim, not a size.
      counts.triangles = static_cast<std::size_t>(
          std::min<std::uint64_t>(counts.triangles + triangles, std::uint64_t{1} << 62));
      counts.vertices = static_cast<std::size_t>(
          std::min<std::uint64_t>(counts.vertices + vertices, std::uint64_t{1} << 62));
    }
  }
  return counts;
}

StatusOr<Asset> read_asset_from_memory(const std::string& bytes, const std::string& base_dir,
                                       const ReadLimits& limits) {
  return load(bytes, base_dir, nullptr, limits);
}

StatusOr<Asset> read_asset_from_memory(const std::string& bytes, const FileMap& files,
                                       const ReadLimits& limits) {
  return load(bytes, "", &files, limits);
}

}  // namespace unfold::gltf
