// The formats Unfold routes to the assimp decoder child (unfold-decode): every extension that
// assimp 5.2 lists (`assimp listext`) and that the native readers (OBJ, OFF, PLY, STL, glTF, GLB)
// do not take, less ".xml" (too generic to route by). Kept here, without assimp, so that the CLI
// and the server can route by extension; tests/scene checks it against the decoder's own list
// (`unfold-decode --list-extensions`).
#pragma once

#include <string>
#include <vector>

namespace unfold::scene {

struct AssimpFormat {
  std::string name;                      // "fbx": the extension without its dot
  std::string extension;                 // ".fbx"
  std::vector<std::string> media_types;  // registered or common ones, possibly none
};

const std::vector<AssimpFormat>& assimp_formats();

// The format for a file name's extension (any case; "mesh.xml" is not routed), or nullptr.
const AssimpFormat* assimp_format_for_path(const std::string& path);

}  // namespace unfold::scene
