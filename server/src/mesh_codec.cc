#include "mesh_codec.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>

#include "unfold/gltf/gltf_repack.h"
#include "unfold/gltf/scene_asset.h"
#include "unfold/io/atlas_io.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/options_json.h"
#include "unfold/scene/assimp_formats.h"
#include "unfold/unwrap_mesh.h"
#include "unfold/voxel/voxel_unwrap.h"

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
  if (bytes.substr(0, 4) == "VOX ") return by_name("vox");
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

// The parameterized primitives of an unwrapped glTF asset as one mesh with a UV per vertex
// (OBJ / PLY conventions: v up). kInvalidArgument when nothing was parameterized.
Status gltf_as_mesh(const SolvedMesh& solved, io::MeshFile* file, std::vector<Vec2d>* uv) {
  StatusOr<std::vector<gltf::UnwrappedPrimitive>> prims =
      solved.stats.value("mode", "") == "repack"
          ? gltf::repacked_primitives(*solved.asset, solved.stats)
          : gltf::unwrapped_primitives(*solved.asset, solved.stats);
  if (!prims.ok()) return prims.status();
  if (prims->empty()) {
    return InvalidArgument(
        "format: no primitive of this glTF asset could be parameterized, so there are no new "
        "texture coordinates to write as a mesh file (the glb / gltf result holds the asset "
        "unchanged, with the reasons in the stats)");
  }
  for (const auto& prim : *prims) {
    const int base = static_cast<int>(file->mesh.positions.size());
    for (std::size_t i = 0; i < prim.positions.size(); ++i) {
      file->mesh.positions.push_back(
          {prim.positions[i][0], prim.positions[i][1], prim.positions[i][2]});
      uv->push_back({prim.texcoords[i][0], 1.0 - prim.texcoords[i][1]});
    }
    for (const auto& t : prim.triangles)
      file->mesh.add_face({base + t[0], base + t[1], base + t[2]});
  }
  return Status::Ok();
}

const std::vector<std::string>& output_names(const DecodedMesh& input) {
  return result_formats(input.is_voxel() ? std::string("vox") : input.format);
}

Status put(std::map<std::string, EncodedAsset>* out, const std::string& format,
           StatusOr<std::string> bytes) {
  if (!bytes.ok()) return Status(bytes.status().code(), format + ": " + bytes.status().message());
  (*out)[format] =
      EncodedAsset{format, by_name(format)->media_types.front(), std::move(bytes).value()};
  return Status::Ok();
}

// A mesh with one UV per vertex as GLB or a self-contained .gltf (gltf::mesh_asset, `stats` in
// its extras), written as the CLI writes it.
StatusOr<std::string> mesh_as_gltf(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                                   const nlohmann::json& stats, bool glb, bool fit) {
  StatusOr<gltf::Asset> asset = gltf::mesh_asset(mesh, uv, stats, fit);
  if (!asset.ok()) return asset.status();
  return gltf::write_asset_to_memory(*asset, glb);
}

// An atlas of an OBJ / OFF / PLY mesh in every output format: OBJ / PLY as the CLI writes them
// (io::encode_mesh_atlas), glTF the mesh split at the seams with the packed UVs.
Status encode_atlas(const io::MeshFile& file, const Atlas& atlas, const nlohmann::json& stats,
                    std::map<std::string, EncodedAsset>* out) {
  if (Status s = put(out, "obj", io::encode_mesh_atlas(file, atlas, io::MeshFormat::kObj)); !s.ok())
    return s;
  if (Status s = put(out, "ply", io::encode_mesh_atlas(file, atlas, io::MeshFormat::kPly)); !s.ok())
    return s;
  const PolygonMesh split = split_mesh(file.mesh, atlas);
  if (Status s = put(out, "glb", mesh_as_gltf(split, atlas.uv, stats, true, false)); !s.ok())
    return s;
  return put(out, "gltf", mesh_as_gltf(split, atlas.uv, stats, false, false));
}

// A voxel model's unwrap as the CLI writes it: GLB (voxel_glb), OBJ / PLY of the surfel mesh.
// `progress` reaches the texture bake and its PNG encoding (both can be canceled).
Status encode_voxels(const voxel::VoxelModel& model, const voxel::VoxelUnwrap& unwrap,
                     std::map<std::string, EncodedAsset>* out, const ProgressCallback& progress) {
  if (Status s = put(out, "glb", voxel::voxel_glb(model, unwrap, progress)); !s.ok()) return s;
  for (const io::MeshFormat format : {io::MeshFormat::kObj, io::MeshFormat::kPly}) {
    io::MeshFile file;
    file.format = format;
    file.mesh = unwrap.surfels.mesh;
    StatusOr<std::string> bytes = unwrap.atlas ? io::encode_mesh_atlas(file, *unwrap.atlas, format)
                                               : io::encode_mesh(file, unwrap.disc->uv, format);
    if (Status s = put(out, io::MeshFormatName(format), std::move(bytes)); !s.ok()) return s;
  }
  return Status::Ok();
}

}  // namespace

// The format tables are never destroyed (built once on first use, then leaked): a worker that
// still encodes a result while the process exits must not read a destroyed table.
const std::vector<FormatInfo>& known_formats() {
  static const std::vector<FormatInfo>& formats = *new std::vector<FormatInfo>{
      {"obj", {".obj"}, {"model/obj", "application/x-tgif", "text/x-obj"}, true, true},
      {"ply",
       {".ply"},
       {"application/x-ply", "model/x-ply", "application/ply", "model/ply"},
       true,
       true},
      {"off", {".off"}, {"model/x-off", "application/x-off", "application/off"}, true, false},
      {"stl",
       {".stl"},
       {"model/stl", "application/sla", "model/x.stl-binary", "model/x.stl-ascii",
        "application/vnd.ms-pki.stl"},
       true,
       false},
      {"glb", {".glb"}, {"model/gltf-binary"}, true, true},
      {"gltf", {".gltf"}, {"model/gltf+json"}, true, true},
      {"vox", {".vox"}, {"model/vnd.magicavoxel", "model/x-vox"}, true, false},
      {"vol", {".vol"}, {"model/x-vol"}, true, false},
  };
  static const std::vector<FormatInfo>& all = *new std::vector<FormatInfo>([] {
    std::vector<FormatInfo> out = formats;
    for (const scene::AssimpFormat& f : scene::assimp_formats()) {
      out.push_back({f.name, {f.extension}, f.media_types, true, false});
    }
    return out;
  }());
  return all;
}

bool is_assimp_format(const std::string& name) {
  for (const scene::AssimpFormat& f : scene::assimp_formats()) {
    if (f.name == name) return true;
  }
  return false;
}

namespace {
scene::DecoderOptions& decoder_options() {
  static scene::DecoderOptions options;
  return options;
}
}  // namespace

void configure_decoder(const scene::DecoderOptions& options) { decoder_options() = options; }

namespace {

// The input format of an upload, as both passes see it: recognised and readable, the bytes not
// empty, and the name its magic gives (GLB by "glTF", MagicaVoxel by "VOX ", whatever the file
// name says).
StatusOr<std::string> input_format(const MeshUpload& upload) {
  StatusOr<const FormatInfo*> format = detect(upload);
  if (!format.ok()) return format.status();
  const FormatInfo& info = **format;
  if (!info.input) {
    return Unsupported("format '" + info.name +
                       "' is not supported yet (supported: " + supported_input_names() + ")");
  }
  if (upload.bytes.empty()) return InvalidMesh("the mesh is empty");
  if (info.name == "glb" || info.name == "gltf") {
    return std::string(upload.bytes.compare(0, 4, "glTF") == 0 ? "glb" : "gltf");
  }
  if (info.name == "vox" || info.name == "vol") {
    return std::string(upload.bytes.compare(0, 4, "VOX ") == 0 ? "vox" : info.name);
  }
  return info.name;
}

bool is_gltf_format(const std::string& format) { return format == "glb" || format == "gltf"; }
bool is_voxel_format(const std::string& format) { return format == "vox" || format == "vol"; }

// A reader's error, its message prefixed with the format unless it names it already.
Status prefixed(const std::string& format, const Status& s) {
  if (s.message().rfind(format, 0) == 0 || s.message().rfind("GLB", 0) == 0) return s;
  return Status(s.code(), format + ": " + s.message());
}

StatusOr<voxel::VoxelModel> read_voxel_upload(const std::string& format, const std::string& bytes) {
  StatusOr<voxel::VoxelModel> model =
      format == "vox" ? voxel::read_vox(bytes) : voxel::read_vol(bytes);
  if (!model.ok()) return prefixed(format, model.status());
  return model;
}

}  // namespace

MeshCost MeshCost::Of(const DecodedMesh& mesh, const MeshUpload& upload) {
  MeshCost cost;
  cost.format = mesh.format;
  cost.faces = mesh.faces;
  cost.voxel = mesh.is_voxel();
  cost.bytes = upload.bytes.size();
  for (const auto& [name, data] : upload.resources) cost.bytes += data.size();
  return cost;
}

StatusOr<MeshCost> probe_request_mesh(const MeshUpload& upload) {
  StatusOr<std::string> format = input_format(upload);
  if (!format.ok()) return format.status();
  MeshCost cost;
  cost.format = *format;
  cost.bytes = upload.bytes.size();
  for (const auto& [name, data] : upload.resources) cost.bytes += data.size();
  if (is_gltf_format(cost.format)) {
    StatusOr<gltf::DeclaredCounts> counts = gltf::probe_asset(upload.bytes);
    if (!counts.ok()) return prefixed(cost.format, counts.status());
    cost.faces = counts->triangles;
  } else if (is_voxel_format(cost.format)) {
    cost.voxel = true;
    StatusOr<voxel::VoxelModel> model = read_voxel_upload(cost.format, upload.bytes);
    if (!model.ok()) return model.status();
    cost.faces = digital::count_surfels(model->volume);
  }
  return cost;
}

// The packer's occupancy grid (1/8 byte) and the bake's RGBA image with its painted mask and
// next-pass copy (about 6 bytes), per texel of packing.resolution squared: peak RSS of chr_cat.vox
// at 4096^2 and 8192^2 rose by 6.3 bytes per texel. 8 leaves room for the PNG.
constexpr double kPerTexel = 8;

// "bake": the baked images of a job together (count x resolution^2 x 4 bytes; they are kept as
// PNG once baked), and one decoded input image at a time (RGBA, at most 4096^2 texels).
constexpr std::size_t kMaxBakeBytes = std::size_t{512} << 20;
constexpr std::size_t kMaxBakeInputBytes = std::size_t{64} << 20;
// Per texel of the image being baked: RGBA, the distance and painted masks, the PNG's copy.
constexpr double kBakePerTexel = 14;

std::size_t estimate_job_memory(const MeshCost& cost, const SolveOptions& options) {
  // Measured peak RSS of unfold (docs/deployment.md, "Limits and hostile clients"): the default
  // preset on a 1M-face disc 4.1 GB, the atlas path 0.72 GB at 1M faces, voxel surfels about as
  // much per face as the default preset; the process itself ~40 MB. The fit takes the largest.
  constexpr double kBase = 48.0 * 1024 * 1024;
  constexpr double kPerFace = 4400;
  constexpr double kPerUploadByte = 4;  // the upload, its decoded copy, the encoded result
  double bytes = kBase + kPerFace * static_cast<double>(cost.faces) +
                 kPerUploadByte * static_cast<double>(cost.bytes);
  if (options.atlas_resolution_given || cost.voxel) {
    const double r = options.atlas.packing.resolution;
    bytes += kPerTexel * r * r;
  }
  if (options.bake) {
    const double r = options.atlas.packing.resolution;
    bytes += kBakePerTexel * r * r + static_cast<double>(kMaxBakeInputBytes);
  }
  return static_cast<std::size_t>(std::min(bytes, 1e18));
}

std::size_t estimate_texture_memory(const SolveOptions& options) {
  if (!options.atlas_resolution_given) return 0;
  const double r = options.atlas.packing.resolution;
  return static_cast<std::size_t>(kPerTexel * r * r);
}

StatusOr<DecodedMesh> decode_request_mesh(const MeshUpload& upload) {
  StatusOr<std::string> format = input_format(upload);
  if (!format.ok()) return format.status();
  DecodedMesh decoded;
  decoded.format = *format;
  if (is_gltf_format(decoded.format)) {
    // A .gltf's external files come as further parts.
    auto files =
        std::make_shared<const gltf::FileMap>(upload.resources.begin(), upload.resources.end());
    StatusOr<gltf::Asset> asset = gltf::read_asset_from_memory(upload.bytes, *files);
    if (!asset.ok()) {
      const Status& s = asset.status();
      // External files that were not sent are the request's defect, not the server's.
      if (s.code() == StatusCode::kIoError) return InvalidMesh(decoded.format + ": " + s.message());
      return prefixed(decoded.format, s);
    }
    decoded.faces = asset->num_triangles();
    decoded.vertices = asset->num_vertices();
    decoded.gltf_texcoord_sets = gltf::triangle_texcoord_sets(*asset);
    if (decoded.faces == 0) return InvalidMesh(decoded.format + ": the asset has no triangles");
    decoded.gltf_bytes = std::make_shared<const std::string>(upload.bytes);
    decoded.gltf_files = std::move(files);
    return decoded;
  }
  if (is_assimp_format(decoded.format)) {
    // Out of this process: the decoder child, its scene validated, converted to a GLB that
    // every later stage reads as glTF input (external textures are never read here).
    StatusOr<scene::Scene> scene =
        scene::decode_in_sandbox(upload.bytes, decoded.format, decoder_options());
    if (!scene.ok()) {
      // A decoder that cannot be started is the server's fault (500), anything else the file's.
      return scene.status();
    }
    StatusOr<gltf::Asset> asset = gltf::scene_asset(*scene, {}, &decoded.conversion);
    if (!asset.ok()) return prefixed(decoded.format, asset.status());
    decoded.conversion["format"] = decoded.format;
    StatusOr<std::string> glb = gltf::write_asset_to_memory(*asset, true);
    if (!glb.ok()) return prefixed(decoded.format, glb.status());
    decoded.faces = asset->num_triangles();
    decoded.vertices = asset->num_vertices();
    decoded.gltf_texcoord_sets = gltf::triangle_texcoord_sets(*asset);
    decoded.gltf_bytes = std::make_shared<const std::string>(std::move(glb).value());
    decoded.gltf_files = std::make_shared<const gltf::FileMap>();
    return decoded;
  }
  if (is_voxel_format(decoded.format)) {
    StatusOr<voxel::VoxelModel> model = read_voxel_upload(decoded.format, upload.bytes);
    if (!model.ok()) return model.status();
    // The surfels are the mesh the solver sees: their count is the face count the limits apply to.
    StatusOr<digital::SurfelMesh> surfels = digital::extract_surfels(model->volume);
    if (!surfels.ok()) {
      return Status(surfels.status().code(), decoded.format + ": " + surfels.status().message());
    }
    if (surfels->mesh.num_faces() == 0) {
      return InvalidMesh(decoded.format + ": the model has no voxels");
    }
    decoded.faces = surfels->mesh.num_faces();
    decoded.vertices = surfels->mesh.num_vertices();
    decoded.voxel = std::make_shared<const voxel::VoxelModel>(std::move(model).value());
    return decoded;
  }
  StatusOr<io::MeshFile> file = io::read_mesh_bytes(upload.bytes, decoded.format);
  if (!file.ok()) return file.status();
  if (file->mesh.num_faces() == 0) return InvalidMesh("the mesh has no faces");
  decoded.faces = file->mesh.num_faces();
  decoded.vertices = file->mesh.num_vertices();
  decoded.file = std::make_shared<const io::MeshFile>(std::move(file).value());
  return decoded;
}

Status parse_solve_options(const nlohmann::json& doc_in, SolveOptions* out) {
  nlohmann::json doc = doc_in.is_null() ? nlohmann::json::object() : doc_in;
  SolveOptions o;
  if (doc.is_object()) {
    if (auto it = doc.find("open_floor"); it != doc.end()) {
      if (!it->is_boolean()) return InvalidArgument("options.open_floor: must be true or false");
      o.open_floor = it->get<bool>();
      doc.erase("open_floor");
    }
    if (auto it = doc.find("overwrite"); it != doc.end()) {
      if (!it->is_boolean()) return InvalidArgument("options.overwrite: must be true or false");
      o.overwrite = it->get<bool>();
      doc.erase("overwrite");
    }
    if (auto it = doc.find("bake"); it != doc.end()) {
      if (!it->is_boolean()) return InvalidArgument("options.bake: must be true or false");
      o.bake = it->get<bool>();
      doc.erase("bake");
      if (o.bake && !o.overwrite) {
        return InvalidArgument(
            "options.bake: needs \"overwrite\": true (the baked textures follow the new UVs in "
            "TEXCOORD_0)");
      }
    }
    if (Status s = take_repack_keys(&doc, &o.repack); !s.ok()) return s;
    o.atlas_resolution_given = doc.contains("packing") && doc["packing"].is_object() &&
                               doc["packing"].contains("resolution");
    if (doc.contains("preset") && doc["preset"].is_string()) {
      o.preset = doc["preset"].get<std::string>();
    }
  }
  if (Status s = parse_atlas_options(doc, &o.parameterize, &o.atlas); !s.ok()) return s;
  o.repack.options.packing = o.atlas.packing;
  *out = std::move(o);
  return Status::Ok();
}

const std::vector<std::string>& result_formats(const std::string& input_format) {
  static const std::vector<std::string>& none = *new std::vector<std::string>();
  static const std::vector<std::string>& voxel = *new std::vector<std::string>{"glb", "obj", "ply"};
  static const std::vector<std::string>& mesh = *new std::vector<std::string>([] {
    std::vector<std::string> names;
    for (const auto& k : known_formats()) {
      if (k.output) names.push_back(k.name);
    }
    return names;
  }());
  if (input_format == "vox" || input_format == "vol") return voxel;
  return by_name(input_format) != nullptr ? mesh : none;
}

StatusOr<std::string> result_format(const DecodedMesh& input, const std::string& requested) {
  if (requested.empty()) {
    if (input.is_voxel()) return std::string("glb");
    const FormatInfo* own = by_name(input.format);
    if (own != nullptr && own->output) return input.format;
    return std::string(is_assimp_format(input.format) ? "glb" : "obj");
  }
  const std::vector<std::string>& names = output_names(input);
  const FormatInfo* f = by_name(lower(requested));
  if (f == nullptr || std::find(names.begin(), names.end(), f->name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    return Unsupported("result format '" + requested + "' is not available" +
                       (input.is_voxel() ? std::string(" for voxel input") : std::string()) +
                       " (expected one of " + list + ")");
  }
  return f->name;
}

std::size_t SolvedMesh::encoded_bytes() const {
  std::size_t n = 0;
  for (const auto& [name, asset] : encoded) n += asset.bytes.size();
  return n;
}

Status check_repack_input(const DecodedMesh& input, const SolveOptions& options) {
  if (!options.repack.repack) return Status::Ok();
  if (input.is_gltf()) {
    const std::vector<int>& sets = input.gltf_texcoord_sets;
    if (std::find(sets.begin(), sets.end(), options.repack.source_texcoord) == sets.end()) {
      return InvalidMesh(input.format + ": no triangle primitive has TEXCOORD_" +
                         std::to_string(options.repack.source_texcoord) +
                         ": no texture coordinates to repack");
    }
    return Status::Ok();
  }
  if (options.repack.source_texcoord != 0) {
    return InvalidArgument("options.source_texcoord: applies to glTF input only, not " +
                           input.format);
  }
  if (input.is_voxel() || input.file->format != io::MeshFormat::kObj) {
    return InvalidMesh(
        input.format +
        ": no texture coordinates to repack (repack reads OBJ vt and glTF TEXCOORD_n)");
  }
  const io::ObjSource& obj = input.file->obj;
  for (std::size_t c = 0; c < obj.corner_texcoords.size(); ++c) {
    const int t = obj.corner_texcoords[c];
    if (t < 0 || static_cast<std::size_t>(t) >= obj.texcoords.size()) {
      return InvalidMesh("obj: face corner " + std::to_string(c) +
                         " names no texture coordinate: nothing to repack");
    }
  }
  if (obj.corner_texcoords.empty())
    return InvalidMesh("obj: no face names a vt: no texture coordinates to repack");
  return Status::Ok();
}

namespace {

// Repack mode: the input's islands packed again, written as the unwrap's outputs are (an OBJ's
// moved vt as the atlas's wedges in every format; a glTF asset with the moved UVs as a new set).
StatusOr<SolvedMesh> repack_mesh(const DecodedMesh& input, const SolveOptions& options,
                                 const ProgressCallback& progress) {
  if (Status s = check_repack_input(input, options); !s.ok()) return s;
  SolvedMesh solved;
  if (!input.is_gltf()) {
    const io::MeshFile& file = *input.file;
    StatusOr<Repack> repack = repack_uvs(file.mesh, file.obj.texcoords, file.obj.corner_texcoords,
                                         options.repack.options, progress);
    if (!repack.ok()) return repack.status();
    const Atlas atlas = repacked_atlas(file.mesh, file.obj.corner_texcoords, *repack);
    solved.stats = repack_stats_to_json(*repack, options.repack.options, file.mesh.num_faces());
    if (Status s = encode_atlas(file, atlas, solved.stats, &solved.encoded); !s.ok()) return s;
    return solved;
  }
  StatusOr<gltf::Asset> asset = gltf::read_asset_from_memory(*input.gltf_bytes, *input.gltf_files);
  if (!asset.ok()) return asset.status();
  gltf::RepackAssetOptions repack;
  repack.repack = options.repack.options;
  repack.source_texcoord = options.repack.source_texcoord;
  repack.overwrite = options.overwrite;
  repack.progress = progress;
  StatusOr<nlohmann::json> stats = gltf::repack_asset(&*asset, repack);
  if (!stats.ok()) return stats.status();
  if (!input.conversion.is_null()) (*stats)["converted"] = input.conversion;
  solved.parameterized_primitives = (*stats)["asset"].value("repacked_primitives", 0);
  solved.stats = std::move(stats).value();
  solved.asset = std::make_shared<const gltf::Asset>(std::move(asset).value());
  return solved;
}

}  // namespace

StatusOr<SolvedMesh> solve_mesh(const DecodedMesh& input, const SolveOptions& options,
                                const ProgressCallback& progress) {
  if (options.repack.repack) return repack_mesh(input, options, progress);
  SolvedMesh solved;
  if (input.is_voxel()) {
    voxel::VoxelUnwrapOptions unwrap_options;
    unwrap_options.parameterize = options.parameterize;
    unwrap_options.atlas = options.atlas;
    unwrap_options.atlas_resolution_given = options.atlas_resolution_given;
    unwrap_options.open_floor = options.open_floor;
    StatusOr<voxel::VoxelUnwrap> unwrap =
        voxel::unwrap_voxels(*input.voxel, unwrap_options, progress);
    if (!unwrap.ok()) return unwrap.status();
    const std::vector<Vec2d>& uv = unwrap->atlas ? unwrap->atlas->uv : unwrap->disc->uv;
    if (!std::all_of(uv.begin(), uv.end(),
                     [](const Vec2d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); }) ||
        (!unwrap->atlas && uv.size() != unwrap->surfels.mesh.num_vertices())) {
      return SolverFailed("the solver returned invalid texture coordinates");
    }
    if (Status s = encode_voxels(*input.voxel, *unwrap, &solved.encoded, progress); !s.ok()) {
      return s;
    }
    solved.stats =
        unwrap->atlas ? atlas_stats_to_json(*unwrap->atlas) : stats_to_json(*unwrap->disc);
    return solved;
  }
  if (!input.is_gltf()) {
    // A disc keeps the disc path (one UV per vertex); anything else becomes the CLI's atlas.
    StatusOr<MeshUnwrap> result =
        unwrap_mesh(input.file->mesh, options.parameterize, options.atlas, progress);
    if (!result.ok()) return result.status();
    if (result->atlas) {
      solved.stats = atlas_stats_to_json(*result->atlas);
      if (Status s = encode_atlas(*input.file, *result->atlas, solved.stats, &solved.encoded);
          !s.ok())
        return s;
      return solved;
    }
    solved.stats = stats_to_json(*result->disc);
    solved.uv = std::move(result->disc->uv);
    return solved;
  }
  // The asset is decoded again from the request's bytes: a job owns its copy, and the decoded
  // input is never shared between threads.
  StatusOr<gltf::Asset> asset = gltf::read_asset_from_memory(*input.gltf_bytes, *input.gltf_files);
  if (!asset.ok()) return asset.status();
  gltf::UnwrapOptions unwrap;
  unwrap.parameterize = options.parameterize;
  unwrap.atlas = options.atlas;
  unwrap.preset = options.preset;
  unwrap.overwrite = options.overwrite;
  unwrap.bake = options.bake;
  unwrap.max_bake_bytes = kMaxBakeBytes;
  unwrap.max_image_side = 4096;
  unwrap.max_image_bytes = kMaxBakeInputBytes;
  unwrap.progress = progress;
  StatusOr<nlohmann::json> stats = gltf::unwrap_asset(&*asset, unwrap);
  if (!stats.ok()) return stats.status();
  if (!input.conversion.is_null()) (*stats)["converted"] = input.conversion;
  solved.parameterized_primitives = (*stats)["asset"].value("parameterized_primitives", 0);
  solved.stats = std::move(stats).value();
  solved.asset = std::make_shared<const gltf::Asset>(std::move(asset).value());
  return solved;
}

StatusOr<SolvedMesh> solved_from_result(const DecodedMesh& input, const EncodedAsset& result,
                                        const nlohmann::json& stats, std::vector<Vec2d> uv,
                                        std::map<std::string, EncodedAsset> encoded) {
  SolvedMesh solved;
  solved.stats = stats;
  if (!encoded.empty() || input.is_voxel()) {
    if (encoded.find(result.format) == encoded.end()) {
      return InvalidMesh("stored result: the " + result.format +
                         " result is not among the stored formats");
    }
    solved.encoded = std::move(encoded);
    return solved;
  }
  if (!input.is_gltf()) {
    if (uv.size() != input.vertices) {
      return InvalidMesh("stored result: " + std::to_string(uv.size()) + " UVs for " +
                         std::to_string(input.vertices) + " vertices");
    }
    solved.uv = std::move(uv);
    return solved;
  }
  StatusOr<gltf::Asset> asset = gltf::read_asset_from_memory(result.bytes, gltf::FileMap{});
  if (!asset.ok()) return asset.status();
  solved.asset = std::make_shared<const gltf::Asset>(std::move(asset).value());
  if (stats.contains("asset") && stats["asset"].is_object()) {
    solved.parameterized_primitives = stats["asset"].value(
        "parameterized_primitives", stats["asset"].value("repacked_primitives", 0));
  }
  return solved;
}

StatusOr<EncodedAsset> encode_result(const DecodedMesh& input, const SolvedMesh& solved,
                                     const std::string& format) {
  const FormatInfo* f = by_name(format);
  if (f == nullptr || !f->output) return Unsupported("cannot write format '" + format + "'");
  if (!solved.encoded.empty() || input.is_voxel()) {
    const auto it = solved.encoded.find(f->name);
    if (it == solved.encoded.end()) {
      return InvalidArgument("format: this result cannot be written as " + f->name);
    }
    return it->second;
  }
  const bool gltf_out = f->name == "glb" || f->name == "gltf";
  const bool glb = f->name == "glb";
  std::string bytes;
  if (input.is_gltf()) {
    if (!solved.asset) return InvalidArgument("the job has no solved asset");
    if (gltf_out) {
      StatusOr<std::string> written = gltf::write_asset_to_memory(*solved.asset, glb);
      if (!written.ok()) return written.status();
      bytes = std::move(written).value();
    } else {
      io::MeshFile file;
      file.format = *io::MeshFormatFromName(f->name);
      std::vector<Vec2d> uv;
      if (Status s = gltf_as_mesh(solved, &file, &uv); !s.ok()) return s;
      StatusOr<std::string> written = io::encode_mesh(file, uv, file.format);
      if (!written.ok()) return written.status();
      bytes = std::move(written).value();
    }
  } else if (gltf_out) {
    StatusOr<std::string> written =
        mesh_as_gltf(input.file->mesh, solved.uv, solved.stats, glb, true);
    if (!written.ok()) return written.status();
    bytes = std::move(written).value();
  } else {
    const std::optional<io::MeshFormat> io_format = io::MeshFormatFromName(format);
    if (!io_format) return Unsupported("cannot write format '" + format + "'");
    StatusOr<std::string> written = io::encode_mesh(*input.file, solved.uv, *io_format);
    if (!written.ok()) return written.status();
    bytes = std::move(written).value();
  }
  return EncodedAsset{f->name, f->media_types.front(), std::move(bytes)};
}

}  // namespace unfold::service
