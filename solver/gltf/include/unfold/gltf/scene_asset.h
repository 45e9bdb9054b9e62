// Neutral scene (unfold/scene/scene.h, what the assimp decoder child returns) -> glTF asset, for
// the existing unwrap pipeline (unwrap_asset): one glTF mesh per scene mesh (one triangle
// primitive: POSITION, NORMAL, COLOR_0, TEXCOORD_0..n-1 as the input had them), the node
// hierarchy with its matrices (a node with several meshes gets one child node per mesh),
// materials with their base colour factor and base colour / normal / emissive /
// metallic-roughness / occlusion textures (embedded PNG / JPEG as buffer-view images; external
// files only where options.texture_dir allows).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "unfold/gltf/gltf_asset.h"
#include "unfold/scene/scene.h"
#include "unfold/scene/scene_message.h"
#include "unfold/status.h"

namespace unfold::gltf {

struct SceneAssetOptions {
  // The folder external texture files are looked up in (the CLI: the input file's folder; a
  // name that is absolute or climbs out with ".." is looked up by its base name there). Empty:
  // external textures are never read (the server), and are counted as dropped.
  std::string texture_dir;
  std::size_t max_texture_file_bytes = std::size_t{64} << 20;  // per external image
};

// `conversion` (optional) receives {"dropped": {what: count, ...} (non-zero counts only),
// "notes": [...], "meshes", "nodes", "materials", "textures"} for the stats. kInvalidMesh when no
// mesh has a triangle (naming what was dropped).
StatusOr<Asset> scene_asset(const scene::Scene& scene, const SceneAssetOptions& options = {},
                            nlohmann::json* conversion = nullptr);

}  // namespace unfold::gltf
