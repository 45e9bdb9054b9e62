// The assimp-routed formats (assimp_formats.h).
#include "unfold/scene/assimp_formats.h"

#include <algorithm>
#include <cctype>

namespace unfold::scene {

const std::vector<AssimpFormat>& assimp_formats() {
  // From `assimp listext` of Debian's assimp-utils 5.2.5, less obj / off / ply / stl / gltf / glb
  // (native readers) and xml.
  // Never destroyed (leaked on purpose): a job still running while the process exits reads it.
  static const std::vector<AssimpFormat>& formats = *new std::vector<AssimpFormat>([] {
    const char* const extensions[] = {
        "3d",     "3ds", "3mf",   "ac",  "ac3d",    "acc",       "amf",     "ase",     "ask",
        "assbin", "b3d", "blend", "bsp", "bvh",     "cob",       "csm",     "dae",     "dxf",
        "enff",   "fbx", "hmp",   "ifc", "ifczip",  "iqm",       "irr",     "irrmesh", "lwo",
        "lws",    "lxo", "md2",   "md3", "md5anim", "md5camera", "md5mesh", "mdc",     "mdl",
        "mesh",   "mot", "ms3d",  "ndo", "nff",     "ogex",      "pk3",     "pmx",     "prj",
        "q3o",    "q3s", "raw",   "scn", "sib",     "smd",       "step",    "stp",     "ter",
        "uc",     "vta", "x",     "x3d", "x3db",    "xgl",       "zae",     "zgl"};
    std::vector<AssimpFormat> out;
    for (const char* e : extensions) out.push_back({e, std::string(".") + e, {}});
    auto add_type = [&](const std::string& name, std::vector<std::string> types) {
      for (auto& f : out) {
        if (f.name == name) f.media_types = std::move(types);
      }
    };
    add_type("dae", {"model/vnd.collada+xml"});
    add_type("3mf", {"model/3mf"});
    add_type("fbx", {"application/x-fbx"});
    add_type("3ds", {"application/x-3ds", "image/x-3ds"});
    add_type("x3d", {"model/x3d+xml"});
    add_type("x3db", {"model/x3d+fastinfoset"});
    add_type("step", {"model/step"});
    add_type("amf", {"application/x-amf"});
    add_type("blend", {"application/x-blender"});
    add_type("dxf", {"image/vnd.dxf"});
    add_type("x", {"model/x-directx"});
    return out;
  }());
  return formats;
}

const AssimpFormat* assimp_format_for_path(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = base.rfind('.');
  if (dot == std::string::npos) return nullptr;
  std::string ext = base.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const auto& f : assimp_formats()) {
    if (f.extension == ext) return &f;
  }
  return nullptr;
}

}  // namespace unfold::scene
