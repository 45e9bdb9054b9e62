#include "mesh_codec.h"

#include <algorithm>
#include <cctype>
#include <string_view>

namespace unfold::service {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string extension_of(const std::string& filename) {
  const std::size_t slash = filename.find_last_of("/\\");
  const std::string base = slash == std::string::npos ? filename : filename.substr(slash + 1);
  const std::size_t dot = base.rfind('.');
  return dot == std::string::npos ? "" : lower(base.substr(dot));
}

const FormatInfo* by_name(const std::string& name) {
  for (const auto& f : known_formats()) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

const FormatInfo* by_extension(const std::string& ext) {
  for (const auto& f : known_formats()) {
    if (std::find(f.extensions.begin(), f.extensions.end(), ext) != f.extensions.end()) return &f;
  }
  return nullptr;
}

const FormatInfo* by_media_type(const std::string& type) {
  for (const auto& f : known_formats()) {
    if (std::find(f.media_types.begin(), f.media_types.end(), type) != f.media_types.end())
      return &f;
  }
  return nullptr;
}

// Media types that say nothing about the format: the filename or the bytes decide.
bool generic_media_type(const std::string& type) {
  return type.empty() || type == "application/octet-stream" || type == "text/plain" ||
         type == "binary/octet-stream";
}

std::string supported_input_names() {
  std::string out;
  for (const auto& f : known_formats()) {
    if (f.input) out += (out.empty() ? "" : ", ") + f.name;
  }
  return out;
}

// The format the upload is in: filename extension, then a specific media type, then the bytes.
StatusOr<const FormatInfo*> detect(const MeshUpload& upload) {
  const std::string ext = extension_of(upload.filename);
  if (const FormatInfo* f = by_extension(ext)) return f;
  if (!generic_media_type(upload.content_type)) {
    if (const FormatInfo* f = by_media_type(upload.content_type)) return f;
    return Unsupported("media type '" + upload.content_type +
                       "' is not a mesh format (supported: " + supported_input_names() + ")");
  }
  const std::string_view bytes(upload.bytes);
  if (bytes.substr(0, 4) == "glTF") return by_name("glb");
  if (auto sniffed = io::SniffMeshFormat(bytes)) return by_name(io::MeshFormatName(*sniffed));
  const std::size_t first = bytes.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && bytes[first] == '{' &&
      bytes.find("\"asset\"") != std::string_view::npos) {
    return by_name("gltf");
  }
  if (!ext.empty()) {
    return Unsupported("file extension '" + ext +
                       "' is not a mesh format (supported: " + supported_input_names() + ")");
  }
  return Unsupported(
      "the mesh format could not be recognised from the name or the bytes "
      "(supported: " +
      supported_input_names() + ")");
}

}  // namespace

const std::vector<FormatInfo>& known_formats() {
  static const std::vector<FormatInfo> formats = {
      {"obj", {".obj"}, {"model/obj", "application/x-tgif", "text/x-obj"}, true, true},
      {"ply",
       {".ply"},
       {"application/x-ply", "model/x-ply", "application/ply", "model/ply"},
       true,
       true},
      {"off", {".off"}, {"model/x-off", "application/x-off", "application/off"}, true, false},
      // glTF / GLB: recognised so they are refused with 415 until unfold_gltf is plugged in.
      {"glb", {".glb"}, {"model/gltf-binary"}, false, false},
      {"gltf", {".gltf"}, {"model/gltf+json"}, false, false},
  };
  return formats;
}

StatusOr<DecodedMesh> decode_request_mesh(const MeshUpload& upload) {
  StatusOr<const FormatInfo*> format = detect(upload);
  if (!format.ok()) return format.status();
  const FormatInfo& info = **format;
  if (!info.input) {
    return Unsupported("format '" + info.name +
                       "' is not supported yet (supported: " + supported_input_names() + ")");
  }
  if (upload.bytes.empty()) return InvalidMesh("the mesh is empty");
  StatusOr<io::MeshFile> file = io::read_mesh_bytes(upload.bytes, info.name);
  if (!file.ok()) return file.status();
  if (file->mesh.num_faces() == 0) return InvalidMesh("the mesh has no faces");
  DecodedMesh decoded;
  decoded.format = info.name;
  decoded.file = std::make_shared<const io::MeshFile>(std::move(file).value());
  return decoded;
}

StatusOr<std::string> result_format(const DecodedMesh& input, const std::string& requested) {
  if (requested.empty()) {
    const FormatInfo* own = by_name(input.format);
    return own != nullptr && own->output ? input.format : std::string("obj");
  }
  const FormatInfo* f = by_name(lower(requested));
  if (f == nullptr || !f->output) {
    std::string names;
    for (const auto& k : known_formats()) {
      if (k.output) names += (names.empty() ? "" : ", ") + k.name;
    }
    return Unsupported("result format '" + requested + "' is not available (expected one of " +
                       names + ")");
  }
  return f->name;
}

StatusOr<EncodedAsset> encode_result(const DecodedMesh& input, const std::vector<Vec2d>& uv,
                                     const std::string& format) {
  const FormatInfo* f = by_name(format);
  if (f == nullptr || !f->output) return Unsupported("cannot write format '" + format + "'");
  const std::optional<io::MeshFormat> io_format = io::MeshFormatFromName(format);
  if (!io_format) return Unsupported("cannot write format '" + format + "'");
  StatusOr<std::string> bytes = io::encode_mesh(*input.file, uv, *io_format);
  if (!bytes.ok()) return bytes.status();
  return EncodedAsset{f->name, f->media_types.front(), std::move(bytes).value()};
}

}  // namespace unfold::service
