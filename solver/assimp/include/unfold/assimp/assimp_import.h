// assimp -> neutral scene (unfold/scene/scene.h). Only the decoder child (unfold-decode) links
// this: the server and the CLI reach assimp through the sandbox (unfold/scene/decode_sandbox.h).
#pragma once

#include <string>

#include "unfold/scene/scene.h"
#include "unfold/status.h"

namespace unfold::assimp {

// Imports `bytes` (a whole file; `hint` its extension without the dot) with Triangulate,
// JoinIdenticalVertices, SortByPType, FindDegenerates (removed), FindInvalidData, FlipUVs (glTF's
// v from the top) and ValidateDataStructure. Point and line meshes, bones, animations, cameras
// and lights are counted in Scene::dropped. The importer gets no file system: files the input
// names (textures, materials, other meshes) are never opened; a texture is kept by name.
// kInvalidMesh with assimp's message when the import fails.
StatusOr<scene::Scene> import_scene(const std::string& bytes, const std::string& hint);

// assimp's own extension list, lower case without dots, sorted ("3ds", "fbx", ...).
std::string extension_list();

}  // namespace unfold::assimp
