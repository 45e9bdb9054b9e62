// The one place mesh formats plug into the service: request bytes -> DecodedMesh (the neutral
// PolygonMesh, or a glTF asset, plus what the format's writer needs), DecodedMesh -> SolvedMesh
// (parameterize, or unwrap every glTF mesh), and SolvedMesh -> result bytes in any output format
// that can hold the result. Handlers and workers never name a format.
//
// Conversions (result_format): OBJ / OFF / PLY input -> obj, ply, glb, gltf (one triangulated
// primitive with TEXCOORD_0; a mesh that is not a disc gets the CLI's atlas: one vt per chart
// corner in OBJ, vertices split at the seams in PLY and glTF); glTF / GLB input -> glb, gltf (the
// whole asset, new UVs added), obj, ply (the parameterized primitives only, in mesh coordinates,
// seams split); voxel input (.vox, .vol) -> glb (the CLI's surfel mesh with TEXCOORD_0, textured
// for .vox), obj, ply. OFF is never an output (it cannot hold texture coordinates).
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "unfold/atlas.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/io/mesh_io.h"
#include "unfold/json/repack_json.h"
#include "unfold/mesh.h"
#include "unfold/parameterize.h"
#include "unfold/scene/decode_sandbox.h"
#include "unfold/status.h"
#include "unfold/voxel/voxel_io.h"

namespace unfold::service {

struct FormatInfo {
  std::string name;                      // "obj"
  std::vector<std::string> extensions;   // ".obj"
  std::vector<std::string> media_types;  // first one is used for results
  bool input = false;                    // decode_request_mesh reads it
  bool output = false;                   // encode_result writes it
};
// Every format the service knows of (inputs and outputs flagged): the native ones, then the
// assimp formats (scene::assimp_formats(), inputs only, decoded by the sandboxed child).
const std::vector<FormatInfo>& known_formats();
// True for the formats decoded by the assimp child.
bool is_assimp_format(const std::string& name);

// How the assimp formats' decoder child runs (path, limits); set once at start, before any
// request (main.cc, from ServerConfig). Defaults: DecoderOptions' own.
void configure_decoder(const scene::DecoderOptions& options);

struct MeshUpload {
  std::string bytes;
  std::string filename;      // multipart part filename, or "" for a raw body
  std::string content_type;  // media type without parameters, lower case ("" if none)
  // Further multipart file parts by filename (a .gltf's buffers and images).
  std::map<std::string, std::string> resources;
};

struct DecodedMesh {
  std::string format;                        // known_formats() name of the input
  std::shared_ptr<const io::MeshFile> file;  // OBJ / OFF / PLY source
  // glTF / GLB source, as decoded (never modified: solve_mesh unwraps a copy).
  std::shared_ptr<const std::string> gltf_bytes;
  std::shared_ptr<const gltf::FileMap> gltf_files;
  std::shared_ptr<const voxel::VoxelModel> voxel;  // .vox / .vol source
  std::size_t faces = 0;     // faces (glTF: triangles of the triangle primitives; voxels: surfels)
  std::size_t vertices = 0;  // vertices (glTF: POSITION counts; voxels: surfel corners)
  // glTF: the n of the TEXCOORD_n sets some triangle primitive has (what a repack can read).
  std::vector<int> gltf_texcoord_sets;
  // An assimp format: gltf_bytes hold the converted asset (GLB) and this what the conversion
  // kept and dropped (gltf::scene_asset's account), put into the stats as "converted".
  nlohmann::json conversion;
  bool is_gltf() const { return gltf_bytes != nullptr; }
  bool is_voxel() const { return voxel != nullptr; }
};

// What a request asks of the solve besides the mesh: the options document's keys (parsed as the
// CLI parses --options: parse_atlas_options, so "charts" and "packing" are accepted).
struct SolveOptions {
  ParameterizeOptions parameterize;
  AtlasOptions atlas;
  bool atlas_resolution_given = false;  // "packing.resolution" was sent (voxels: else sized)
  bool open_floor = false;              // "open_floor": voxel input only (the CLI's --open-floor)
  // "overwrite": glTF input only (the CLI's options.overwrite): the new UVs become TEXCOORD_0,
  // the old TEXCOORD_0 moves to the first free set and the textures follow it.
  bool overwrite = false;
  // "bake": glTF input with "overwrite": true only (the CLI's --bake): the textures follow the
  // new UVs (gltf::UnwrapOptions::bake), at most kMaxBakeBytes of baked images per job.
  bool bake = false;
  std::string preset = "abf_like";  // the options' preset, recorded in glTF stats
  // "mode": "repack" and its keys (repack_json.h): the input's UV islands packed again instead of
  // a new parameterization; its packing is the document's "packing".
  RepackRequest repack;
};
// `doc` an object (or null: defaults). kInvalidArgument naming the key on error.
Status parse_solve_options(const nlohmann::json& doc, SolveOptions* out);

// A repack needs UVs to repack: kInvalidMesh (-> 422) when the decoded input has none (an OBJ
// some of whose face corners name no vt, OFF / PLY / voxels, a glTF asset without
// TEXCOORD_<source_texcoord> on a triangle primitive). OK when no repack is asked for.
Status check_repack_input(const DecodedMesh& input, const SolveOptions& options);

// What a job will cost, from the cheap pass over an upload (probe_request_mesh) or from the
// decoded mesh (Of): the limits and the memory budget are checked on it before a job exists.
struct MeshCost {
  std::string format;
  std::size_t faces = 0;  // declared or counted faces (glTF: triangles; voxels: surfels)
  std::size_t bytes = 0;  // the upload and its resource parts
  bool voxel = false;
  static MeshCost Of(const DecodedMesh& mesh, const MeshUpload& upload);
};

// The cheap pass, in time linear in the upload and memory at most a few times it (voxels: the
// dense grid the reader's limits bound): the format, the container checks, and the face count
// that the file's headers and accessors declare (glTF and GLB, Draco and meshopt included) or
// that the voxel occupancy gives (surfels, without extracting them). OBJ / OFF / PLY are counted
// by the decode itself, whose memory is linear in the upload: faces 0 here. The same errors as
// decode_request_mesh for what it finds.
StatusOr<MeshCost> probe_request_mesh(const MeshUpload& upload);

// The peak memory a job is expected to take, in bytes. A model fitted to peak RSS measured on
// this service (docs/deployment.md, "Limits and hostile clients"): per face of the solve, per
// upload byte, and per texel of a requested packing resolution (the atlas' raster and voxel
// textures).
std::size_t estimate_job_memory(const MeshCost& cost, const SolveOptions& options);
// The part of it that the packing resolution alone takes (its raster and texture), for a
// requested resolution; 0 when none was requested.
std::size_t estimate_texture_memory(const SolveOptions& options);

// kUnsupported (-> 415) when the format is not recognised or not supported, kInvalidMesh
// (-> 422) when the bytes are not a valid file of the recognised format (naming the defect).
StatusOr<DecodedMesh> decode_request_mesh(const MeshUpload& upload);

// The format a result is written in: `requested` ("" = the input's own format when it can hold
// UVs, else obj; voxel input: glb). kUnsupported for a name that is not an output format of this
// input.
StatusOr<std::string> result_format(const DecodedMesh& input, const std::string& requested);

struct EncodedAsset {
  std::string format;        // "obj"
  std::string content_type;  // "model/obj"
  std::string bytes;
};

// A succeeded solve, enough to encode the result in every output format.
struct SolvedMesh {
  std::vector<Vec2d> uv;                     // OBJ / OFF / PLY disc: one per mesh vertex
  std::shared_ptr<const gltf::Asset> asset;  // glTF input: the asset with the new UVs
  // An atlas of an OBJ / OFF / PLY mesh, or voxel input: the result in every output format of
  // the input, encoded by solve_mesh (by format name).
  std::map<std::string, EncodedAsset> encoded;
  nlohmann::json stats;  // stats_to_json, atlas_stats_to_json, or unwrap_asset's document
  int parameterized_primitives = 0;  // glTF input
  std::size_t encoded_bytes() const;
};

// Parameterizes an OBJ / OFF / PLY mesh (a disc as one chart, anything else as the CLI's atlas:
// unwrap_mesh), unwraps every mesh of a glTF asset (primitives that cannot be parameterized pass
// through with their reason in the stats; when none can be, the first reason is the error), or
// unwraps a voxel model's surfels (unwrap_voxels). The preset is recorded in glTF stats.
StatusOr<SolvedMesh> solve_mesh(const DecodedMesh& input, const SolveOptions& options,
                                const ProgressCallback& progress);

// A SolvedMesh rebuilt from a stored result (--data-dir): `encoded` (an atlas or voxel
// result), else `uv` for OBJ / OFF / PLY input, else the glTF result (self-contained .glb /
// .gltf) read back as the solved asset.
StatusOr<SolvedMesh> solved_from_result(const DecodedMesh& input, const EncodedAsset& result,
                                        const nlohmann::json& stats, std::vector<Vec2d> uv,
                                        std::map<std::string, EncodedAsset> encoded = {});
// The formats GET /v1/jobs/{id}/result?format= can give for input in `input_format` (a
// known_formats() name): voxel input glb, obj, ply; any other known input every output format;
// an unknown name none. The job document's result.formats.
const std::vector<std::string>& result_formats(const std::string& input_format);

// `format` from result_format(). kInvalidArgument (-> 422) when this result cannot be written in
// that format.
StatusOr<EncodedAsset> encode_result(const DecodedMesh& input, const SolvedMesh& solved,
                                     const std::string& format);

}  // namespace unfold::service
