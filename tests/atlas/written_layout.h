// Reads the UV layout back from a file the tool wrote, as any reader would, for
// measure_layout_defects: OBJ (one vertex per distinct v/vt pair), PLY (s, t per vertex), glTF
// (gltf::stored_layouts: our TEXCOORD sets, Draco decoded). Shared by the atlas tests and the
// unfold_layout_check tool.
#pragma once

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "unfold/gltf/gltf_asset.h"
#include "unfold/io/mesh_io.h"
#include "unfold/layout_defects.h"

namespace unfold::atlas_test {

struct WrittenLayout {
  std::string name;  // "file" or "mesh N"
  PolygonMesh mesh;
  std::vector<Vec2d> uv;
};

// OBJ: v, vt and f v/vt[/vn] statements (negative indices counted from the end so far).
inline StatusOr<WrittenLayout> read_obj_layout(const std::string& path) {
  std::ifstream in(path);
  if (!in) return IoError(path + ": cannot open");
  std::vector<Vec3d> v;
  std::vector<Vec2d> vt;
  WrittenLayout out{"file", {}, {}};
  std::map<std::pair<int, int>, int> vertex_of;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (key == "v") {
      Vec3d p{};
      s >> p[0] >> p[1] >> p[2];
      v.push_back(p);
    } else if (key == "vt") {
      Vec2d t{};
      s >> t[0] >> t[1];
      vt.push_back(t);
    } else if (key == "f") {
      std::vector<int> face;
      std::string corner;
      while (s >> corner) {
        const std::size_t slash = corner.find('/');
        if (slash == std::string::npos) return InvalidMesh(path + ": a face corner without vt");
        int a = std::atoi(corner.c_str()), b = std::atoi(corner.c_str() + slash + 1);
        a = a < 0 ? static_cast<int>(v.size()) + a : a - 1;
        b = b < 0 ? static_cast<int>(vt.size()) + b : b - 1;
        if (a < 0 || b < 0 || a >= static_cast<int>(v.size()) || b >= static_cast<int>(vt.size()))
          return InvalidMesh(path + ": index out of range");
        auto [it, inserted] = vertex_of.emplace(std::make_pair(a, b), static_cast<int>(out.uv.size()));
        if (inserted) {
          out.mesh.positions.push_back(v[a]);
          out.uv.push_back(vt[b]);
        }
        face.push_back(it->second);
      }
      out.mesh.add_face(face);
    }
  }
  return out;
}

// Every layout of the file at `path` (.obj, .ply: one; .gltf / .glb: one per unwrapped mesh).
inline StatusOr<std::vector<WrittenLayout>> read_written_layouts(const std::string& path) {
  const std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  if (ext == ".obj") {
    StatusOr<WrittenLayout> obj = read_obj_layout(path);
    if (!obj.ok()) return obj.status();
    return std::vector<WrittenLayout>{std::move(obj).value()};
  }
  if (ext == ".ply") {
    StatusOr<io::MeshFile> file = io::read_mesh_file(path);
    if (!file.ok()) return file.status();
    const std::vector<double>* s = nullptr;
    const std::vector<double>* t = nullptr;
    for (const auto& p : file->ply.extra_vertex_properties) {
      if (p.name == "s") s = &p.values;
      if (p.name == "t") t = &p.values;
    }
    if (!s || !t) return InvalidMesh(path + ": no s, t vertex properties");
    WrittenLayout out{"file", std::move(file->mesh), {}};
    for (std::size_t i = 0; i < s->size(); ++i) out.uv.push_back({(*s)[i], (*t)[i]});
    return std::vector<WrittenLayout>{std::move(out)};
  }
  StatusOr<gltf::Asset> asset = gltf::read_asset(path);
  if (!asset.ok()) return asset.status();
  StatusOr<std::vector<gltf::StoredLayout>> stored = gltf::stored_layouts(*asset);
  if (!stored.ok()) return stored.status();
  std::vector<WrittenLayout> out;
  for (auto& l : *stored) out.push_back({"mesh " + std::to_string(l.mesh), std::move(l.mesh_data), std::move(l.uv)});
  return out;
}

}  // namespace unfold::atlas_test
