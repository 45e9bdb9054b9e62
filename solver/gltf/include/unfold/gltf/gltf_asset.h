// glTF 2.0 assets through the unwrapper: read (.gltf + .bin + images, data URIs, .glb; Draco and
// sparse / quantized accessors decoded) -> unwrap (every triangle primitive gets new UVs, each
// glTF mesh parameterized once) -> write (.gltf / .glb, optionally Draco-compressed).
//
// The stages mirror gltfpack's parse / process / write around one opaque Asset. Nothing here
// exposes tinygltf or Draco; errors cross as Status (kInvalidMesh names the defect, kUnsupported
// names the feature, kIoError names the file).
#pragma once

#include <array>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "unfold/atlas.h"
#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold::gltf {

// A decoded glTF asset. Draco primitives are already decompressed into plain accessors.
class Asset {
 public:
  struct Impl;  // defined in src/model.h
  explicit Asset(std::unique_ptr<Impl> impl);
  Asset(Asset&&) noexcept;
  Asset& operator=(Asset&&) noexcept;
  ~Asset();

  bool had_draco() const;  // some primitive came in with KHR_draco_mesh_compression
  int num_meshes() const;
  // Triangles of the triangle primitives (lists, strips, fans) and POSITION counts, summed
  // over the meshes (node instancing not multiplied out): a size check before any solve.
  std::size_t num_triangles() const;
  std::size_t num_vertices() const;
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// A mesh with one UV per vertex (an atlas's mesh split at its seams, or a disc's layout) as an
// Asset that write_asset writes like any unwrapped one (.gltf / .glb / Draco, the written file's
// defects measured and restated): one node, one triangle primitive (polygons fanned from their
// first corner) with POSITION, TEXCOORD_0 (v from the top, as glTF wants) and 32-bit indices,
// `stats` (timings left out) in the mesh's extras.unfold. With `fit`, the UVs are first scaled
// into [0,1]^2 keeping their aspect ratio (a disc's layout; an atlas is already packed there).
// kInvalidArgument when uv does not have one entry per vertex or the mesh has no face.
StatusOr<Asset> mesh_asset(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                           const nlohmann::json& stats, bool fit = false);

// True for the extensions this library reads and writes (".gltf", ".glb", any case).
bool is_gltf_path(const std::string& path);

struct ReadLimits {
  std::size_t max_file_bytes = std::size_t{1} << 30;  // whole file (GLB or .gltf JSON)
  int max_json_depth = 64;                            // nesting of the JSON document
};

// Reads a .gltf (external buffers and images relative to its folder, or data URIs) or a .glb.
StatusOr<Asset> read_asset(const std::string& path, const ReadLimits& limits = {});
// Same, from bytes in memory (GLB when they start with "glTF", else JSON). External files are
// looked up in `base_dir`; an empty base_dir refuses external files (for fuzzing / servers).
StatusOr<Asset> read_asset_from_memory(const std::string& bytes, const std::string& base_dir,
                                       const ReadLimits& limits = {});

// External files held in memory, by URI (percent-decoded): a server's multipart parts.
using FileMap = std::map<std::string, std::string>;
// Same, with external buffers and images looked up in `files` (by URI, else by a unique base
// name) and never on disk. A file the asset names but `files` lacks is kInvalidMesh.
StatusOr<Asset> read_asset_from_memory(const std::string& bytes, const FileMap& files,
                                       const ReadLimits& limits = {});

// The cheap pass a server makes before it decodes anything: the container and JSON checks of
// read_asset_from_memory, then the triangle and vertex counts that the accessors of the triangle
// primitives declare (Draco and meshopt primitives too: their accessors keep their counts),
// without reading a buffer. A count the full read would refuse is reported as declared.
struct DeclaredCounts {
  std::size_t triangles = 0;  // of every mesh's triangle primitives (lists, strips, fans)
  std::size_t vertices = 0;   // POSITION counts of those primitives
};
StatusOr<DeclaredCounts> probe_asset(const std::string& bytes, const ReadLimits& limits = {});

struct UnwrapOptions {
  ParameterizeOptions parameterize;
  AtlasOptions atlas;  // charts and packing, for surfaces that are not discs
  std::string preset = "abf_like";  // recorded in the stats and the mesh extras
  // false: new UVs go to the first free TEXCOORD_n. true: they become TEXCOORD_0 and the old
  // TEXCOORD_0 moves to a free slot, with the primitive's material texCoord references updated.
  bool overwrite = false;
  // Needs overwrite. The textures that the re-unwrapped primitives' materials sampled on the old
  // TEXCOORD_0 (base colour, metallic-roughness, occlusion, emissive) are re-sampled onto the new
  // layout: one new PNG of atlas.packing.resolution^2 texels per (glTF mesh, old texture), the
  // materials pointed at it on TEXCOORD_0, unused old images dropped. Normal maps stay on the
  // old set (kept by overwrite), with a note in the stats. A texture with KHR_texture_transform
  // is kUnsupported. See unfold/uvimage/texture_bake.h for the sampling.
  bool bake = false;
  int bake_gutter = 8;  // texels the baked charts are dilated into the empty space, >= 0
  // Bounds, checked before anything is allocated: the baked images together (count x
  // resolution^2 x 4 bytes), and each decoded input image (side, RGBA bytes).
  std::size_t max_bake_bytes = std::size_t{1} << 30;
  int max_image_side = 8192;
  std::size_t max_image_bytes = std::size_t{256} << 20;
  ProgressCallback progress;
};

// Parameterizes every glTF mesh once (its triangle primitives welded by position into one
// surface; when that is not a disc, each primitive on its own) and writes the new UVs into the
// asset, with the stats in each mesh's extras.unfold. Primitives that cannot be parameterized
// (not a disc, ...) pass through unchanged with the reason in the stats.
//
// Returns the stats document: the CLI's keys for the whole asset at the top level, plus
// "asset" (counts) and "meshes": [{mesh, name, status, reason?, stats?, primitives: [{primitive,
// mode, status, reason?, texcoord?, stats?}]}]; with bake also "baked_textures",
// "bake_resolution" and "bake": {baked_textures, bake_resolution, dropped_images, images: [{mesh,
// old_texture, old_image, slots, texture, width, height, png_bytes}], notes}. Errors: kCancelled
// (progress callback), kInvalidMesh for accessor data that cannot be read or an image that cannot
// be decoded (or is over the limits), kInvalidArgument for bake without overwrite or over
// max_bake_bytes, kUnsupported for a baked texture with KHR_texture_transform or without a PNG /
// JPEG source.
StatusOr<nlohmann::json> unwrap_asset(Asset* asset, const UnwrapOptions& options);

enum class DracoOutput { kAuto, kOn, kOff };  // kAuto: Draco out when Draco came in

struct WriteOptions {
  bool embed = false;  // .gltf only: buffer and images as data URIs instead of files beside it
  DracoOutput draco = DracoOutput::kAuto;
  int draco_position_bits = 16;
  int draco_texcoord_bits = 14;  // raised per mesh where the decoded UVs would flip or overlap
  int draco_normal_bits = 10;
  int draco_color_bits = 10;
  int draco_generic_bits = 12;
};

// What the written file holds, per unwrapped glTF mesh, measured on its UVs as decoded
// (measure_layout_defects); the same numbers go into the mesh's extras.unfold.stats.
struct MeshWriteReport {
  int flipped_faces = 0;
  int overlapping_faces = 0;
  // Faces that Draco's quantization flipped or pushed into another triangle at fewer bits, fixed
  // by raising the mesh's texcoord bits.
  int quantization_fixes = 0;
  int draco_texcoord_bits = 0;  // the bits used (0: not Draco-compressed)
};
struct WriteReport {
  std::map<int, MeshWriteReport> meshes;  // by glTF mesh index
};

// Writes `asset` as .glb (one buffer, images moved into it) or .gltf (the buffer as
// <name>.bin beside it and external images copied beside it, or everything embedded). With
// Draco, each unwrapped mesh's texcoord bits are raised from options.draco_texcoord_bits until
// the decoded UVs have no more flipped or overlapping faces than the float ones (at most 30).
Status write_asset(const Asset& asset, const std::string& path, const WriteOptions& options = {},
                   WriteReport* report = nullptr);
// The same in memory: GLB bytes (glb), else one self-contained .gltf (buffer and images as data
// URIs whatever options.embed says).
StatusOr<std::string> write_asset_to_memory(const Asset& asset, bool glb,
                                            const WriteOptions& options = {},
                                            WriteReport* report = nullptr);

// The stats document of unwrap_asset with the written file's numbers: each unwrapped mesh's
// flipped_faces, overlapping_faces, quantization_fixes (added) and draco_texcoord_bits from
// `report`, and the top level's sums over the meshes.
void restate_written_stats(const WriteReport& report, nlohmann::json* stats);

// The triangles unwrap_asset parameterized, one entry per parameterized primitive, in the
// mesh's own coordinates (node transforms not applied), each vertex with its new UV (seams
// already split). `stats` is what unwrap_asset returned for this asset.
struct UnwrappedPrimitive {
  int mesh = 0, primitive = 0;
  std::string mesh_name;
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<double, 2>> texcoords;
  std::vector<std::array<int, 3>> triangles;
};
StatusOr<std::vector<UnwrappedPrimitive>> unwrapped_primitives(const Asset& asset,
                                                               const nlohmann::json& stats);

// The new UVs of each glTF mesh as stored in `asset` (unwrapped here, or read back from a written
// file: Draco, normalized-integer and float TEXCOORD accessors decoded as any reader would), for
// measure_layout_defects (unfold/layout_defects.h). Which primitives and TEXCOORD sets are ours
// comes from the mesh's extras.unfold; meshes without them are left out. One vertex per stored
// vertex, the triangles in the file's winding, v measured from the bottom as in the atlas.
struct StoredLayout {
  int mesh = 0;
  PolygonMesh mesh_data;
  std::vector<Vec2d> uv;
};
StatusOr<std::vector<StoredLayout>> stored_layouts(const Asset& asset);

}  // namespace unfold::gltf
