// Repacking a glTF asset's own UVs (unfold/repack.h): per glTF mesh, its triangle primitives'
// TEXCOORD_n (options.source_texcoord) islands packed again into [0,1]^2, each moved rigidly.
// The moved UVs are a new set like the unwrapper's: the first free TEXCOORD_n, or TEXCOORD_0
// with `overwrite` (the old set moves to a free slot, materials follow it).
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "unfold/gltf/gltf_asset.h"
#include "unfold/repack.h"
#include "unfold/status.h"

namespace unfold::gltf {

struct RepackAssetOptions {
  RepackOptions repack;
  int source_texcoord = 0;  // the TEXCOORD_n set whose islands are repacked
  bool overwrite = false;
  ProgressCallback progress;
};

// Per glTF mesh, the triangle primitives that have TEXCOORD_<source_texcoord> are welded by
// position and UV (glTF splits vertices at hard edges, which must not split an island) and
// repacked together; every vertex keeps its index and gets its moved UV, so nothing else of the
// primitive changes. Primitives without the set pass through with the reason in the stats.
//
// Returns the stats: repack_stats_to_json's keys for the whole asset (counts summed, the
// efficiencies weighted by faces: each mesh has its own [0,1]^2), plus "asset" {meshes,
// primitives, repacked_primitives, passed_through_primitives, source_texcoord} and "meshes":
// [{mesh, name, status, stats?, primitives: [{primitive, mode, status ("repacked" or
// "passed_through"), reason?, texcoord?, texcoord_attribute?, old_texcoord_0_moved_to?}]}].
// Errors: kInvalidMesh when no triangle primitive has the set (or accessor data cannot be read),
// kCancelled.
StatusOr<nlohmann::json> repack_asset(Asset* asset, const RepackAssetOptions& options);

// The repacked primitives (unwrapped_primitives' shape: each vertex with its moved UV, v from the
// top, triangles listed), from what repack_asset returned for this asset.
StatusOr<std::vector<UnwrappedPrimitive>> repacked_primitives(const Asset& asset,
                                                              const nlohmann::json& stats);

// The n of every TEXCOORD_n that some triangle primitive of the asset has, ascending.
std::vector<int> triangle_texcoord_sets(const Asset& asset);

}  // namespace unfold::gltf
