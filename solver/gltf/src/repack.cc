// glTF repack (gltf_repack.h): per mesh, the triangle primitives with the source UV set welded by
// (position, UV) into one PolygonMesh whose corners index the welded UVs, repack_uvs() on it, and
// each primitive's vertices given their welded vertex's moved UV in a new TEXCOORD accessor.
#include <algorithm>
#include <cstring>
#include <map>
#include <set>

#include "model.h"
#include "unfold/gltf/gltf_repack.h"
#include "unfold/json/repack_json.h"
#include "unwrap_parts.h"

namespace unfold::gltf {
namespace {

using Json = nlohmann::json;

bool is_triangles(int mode) {
  return mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
         mode == TINYGLTF_MODE_TRIANGLE_FAN;
}

// A primitive taking part: its triangles, its source UVs and its vertices' welded indices.
struct Member {
  TrianglePrim prim;
  AccessorData texcoord;
  std::vector<int> weld;  // per input vertex: welded vertex, -1 when no triangle uses it
};

// The moved UVs as a new TEXCOORD accessor of the member's primitive; returns the slot used.
int write_texcoords(tinygltf::Model* model, int m, const Member& member, const Repack& repack,
                    bool overwrite, int* moved_from0) {
  tinygltf::Primitive& prim = model->meshes[m].primitives[member.prim.index];
  *moved_from0 = -1;
  AccessorData uv = make_accessor_data(static_cast<std::size_t>(member.texcoord.count), 2,
                                       TINYGLTF_COMPONENT_TYPE_FLOAT);
  for (int v = 0; v < uv.count; ++v) {
    // A vertex no triangle uses keeps its old UV (it is never drawn).
    const int w = member.weld[v];
    const float f[2] = {static_cast<float>(w >= 0 ? repack.uv[w][0] : member.texcoord.get(v, 0)),
                        static_cast<float>(w >= 0 ? repack.uv[w][1] : member.texcoord.get(v, 1))};
    std::memcpy(uv.bytes.data() + static_cast<std::size_t>(v) * 8, f, 8);
  }
  const int accessor = add_accessor(model, uv, TINYGLTF_TYPE_VEC2, true, true);
  int slot = first_free_texcoord(prim.attributes, -1);
  if (overwrite) {
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
      *moved_from0 = first_free_texcoord(prim.attributes, 0);
      prim.attributes["TEXCOORD_" + std::to_string(*moved_from0)] = it->second;
    }
    slot = 0;
  }
  prim.attributes["TEXCOORD_" + std::to_string(slot)] = accessor;
  return slot;
}

double num(const Json& j, const char* key) {
  auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : 0.0;
}

// The meshes' repack stats as one: counts summed, the worst shape error, the efficiencies
// weighted by faces.
Json aggregate(const std::vector<Json>& parts) {
  Json out = parts.front();
  double faces = 0;
  for (const Json& p : parts) faces += num(p, "faces");
  for (const char* key : {"faces", "islands", "stacks", "stacked_islands"}) {
    long long sum = 0;
    for (const Json& p : parts) sum += static_cast<long long>(num(p, key));
    out[key] = sum;
  }
  for (const char* key : {"packing_efficiency_before", "packing_efficiency"}) {
    double sum = 0;
    for (const Json& p : parts) sum += num(p, key) * num(p, "faces");
    out[key] = faces > 0 ? sum / faces : 0.0;
  }
  double worst = 0;
  int padding = parts.front().value("padding", 0);
  Json notes = Json::array();
  for (const Json& p : parts) {
    worst = std::max(worst, num(p, "max_shape_error"));
    padding = std::min(padding, p.value("padding", 0));
    for (const auto& n : p["notes"]) notes.push_back(n);
  }
  out["max_shape_error"] = worst;
  out["padding"] = padding;
  out["notes"] = notes;
  return out;
}

}  // namespace

std::vector<int> triangle_texcoord_sets(const Asset& asset) {
  std::set<int> sets;
  for (const auto& mesh : asset.impl().model.meshes) {
    for (const auto& prim : mesh.primitives) {
      if (!is_triangles(prim.mode)) continue;
      for (const auto& [name, accessor] : prim.attributes) {
        if (name.rfind("TEXCOORD_", 0) != 0) continue;
        const std::string n = name.substr(9);
        if (!n.empty() && n.size() < 4 && n.find_first_not_of("0123456789") == std::string::npos) {
          sets.insert(std::stoi(n));
        }
      }
    }
  }
  return {sets.begin(), sets.end()};
}

StatusOr<std::vector<UnwrappedPrimitive>> repacked_primitives(const Asset& asset,
                                                              const Json& stats) {
  const tinygltf::Model& model = asset.impl().model;
  std::vector<UnwrappedPrimitive> out;
  if (!stats.contains("meshes") || !stats["meshes"].is_array()) return out;
  for (const Json& mj : stats["meshes"]) {
    const int m = mj.value("mesh", -1);
    if (m < 0 || m >= static_cast<int>(model.meshes.size()) || !mj.contains("primitives")) continue;
    for (const Json& pj : mj["primitives"]) {
      const int p = pj.value("primitive", -1);
      if (pj.value("status", "") != "repacked" || p < 0 ||
          p >= static_cast<int>(model.meshes[m].primitives.size())) {
        continue;
      }
      const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      const auto tex = prim.attributes.find(pj.value("texcoord_attribute", ""));
      if (tex == prim.attributes.end())
        return InvalidMesh(what + ": the repacked primitive lost its texture coordinates");
      TrianglePrim tp;
      AccessorData td;
      if (Status s = collect(model, m, p, &tp); !s.ok()) return s;
      if (Status s = read_accessor(model, tex->second, what + " TEXCOORD", &td); !s.ok()) return s;
      if (td.count != tp.positions.count || td.components != 2) {
        return InvalidMesh(what + ": POSITION and TEXCOORD do not match");
      }
      UnwrappedPrimitive u;
      u.mesh = m;
      u.primitive = p;
      u.mesh_name = model.meshes[m].name;
      for (int i = 0; i < td.count; ++i) {
        u.positions.push_back(
            {tp.positions.get(i, 0), tp.positions.get(i, 1), tp.positions.get(i, 2)});
        u.texcoords.push_back({td.get(i, 0), td.get(i, 1)});
      }
      for (std::size_t t = 0; t + 2 < tp.corners.size(); t += 3) {
        u.triangles.push_back({static_cast<int>(tp.corners[t]), static_cast<int>(tp.corners[t + 1]),
                               static_cast<int>(tp.corners[t + 2])});
      }
      out.push_back(std::move(u));
    }
  }
  return out;
}

StatusOr<Json> repack_asset(Asset* asset, const RepackAssetOptions& options) {
  tinygltf::Model& model = asset->impl().model;
  const std::string source = "TEXCOORD_" + std::to_string(options.source_texcoord);
  Json meshes = Json::array();
  std::vector<Json> mesh_stats;
  std::map<std::pair<int, int>, int> moved;
  int n_prims = 0, n_repacked = 0, n_pass = 0;
  for (int m = 0; m < static_cast<int>(model.meshes.size()); ++m) {
    Json prim_json = Json::array();
    std::vector<Member> members;
    for (int p = 0; p < static_cast<int>(model.meshes[m].primitives.size()); ++p) {
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      ++n_prims;
      Json pj = {{"primitive", p}, {"mode", mode_name(prim.mode)}};
      const auto tex = prim.attributes.find(source);
      Member member;
      if (!is_triangles(prim.mode)) {
        pj["reason"] = std::string("not triangles (") + mode_name(prim.mode) + ")";
      } else if (tex == prim.attributes.end()) {
        pj["reason"] = "no " + source + " to repack";
      } else {
        const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
        if (Status s = collect(model, m, p, &member.prim); !s.ok()) return s;
        if (Status s = read_accessor(model, tex->second, what + " " + source, &member.texcoord);
            !s.ok())
          return s;
        if (member.texcoord.count != member.prim.positions.count ||
            member.texcoord.components != 2) {
          return InvalidMesh(what + ": " + source + " does not match POSITION");
        }
        if (member.prim.corners.empty()) pj["reason"] = "no non-degenerate triangles";
      }
      if (pj.contains("reason")) {
        pj["status"] = "passed_through";
        ++n_pass;
      } else {
        members.push_back(std::move(member));
      }
      prim_json.push_back(pj);
    }
    Json mesh_json = {{"mesh", m}, {"name", model.meshes[m].name}};
    if (!members.empty()) {
      // Welded by exact position and UV: glTF splits a vertex wherever a normal or a UV changes,
      // and only the UV change is a seam between islands.
      PolygonMesh welded;
      std::vector<Vec2d> uv;
      std::vector<int> corner_uv;
      std::map<std::array<double, 5>, int> by_key;
      for (Member& member : members) {
        const TrianglePrim& tp = member.prim;
        member.weld.assign(tp.positions.count, -1);
        for (std::size_t t = 0; t + 2 < tp.corners.size(); t += 3) {
          std::vector<int> face(3);
          for (int k = 0; k < 3; ++k) {
            const uint32_t v = tp.corners[t + k];
            if (member.weld[v] < 0) {
              const std::array<double, 5> key = {tp.positions.get(v, 0), tp.positions.get(v, 1),
                                                 tp.positions.get(v, 2), member.texcoord.get(v, 0),
                                                 member.texcoord.get(v, 1)};
              const auto [it, inserted] = by_key.emplace(key, static_cast<int>(uv.size()));
              if (inserted) {
                welded.positions.push_back({key[0], key[1], key[2]});
                uv.push_back({key[3], key[4]});
              }
              member.weld[v] = it->second;
            }
            face[k] = member.weld[v];
          }
          welded.add_face(face);
        }
      }
      corner_uv = welded.face_indices;  // welded vertex = welded UV
      StatusOr<Repack> repack = repack_uvs(welded, uv, corner_uv, options.repack, options.progress);
      if (!repack.ok()) return repack.status();
      for (const Member& member : members) {
        int from0 = -1;
        const int slot = write_texcoords(&model, m, member, *repack, options.overwrite, &from0);
        if (from0 >= 0) moved[{m, member.prim.index}] = from0;
        Json& pj = prim_json[member.prim.index];
        pj["status"] = "repacked";
        pj["texcoord"] = slot;
        pj["texcoord_attribute"] = "TEXCOORD_" + std::to_string(slot);
        if (from0 >= 0) pj["old_texcoord_0_moved_to"] = from0;
        ++n_repacked;
      }
      mesh_json["stats"] = repack_stats_to_json(*repack, options.repack, welded.num_faces());
      mesh_stats.push_back(mesh_json["stats"]);
    }
    mesh_json["status"] = members.empty()                      ? "passed_through"
                          : members.size() == prim_json.size() ? "repacked"
                                                               : "partial";
    mesh_json["primitives"] = prim_json;
    meshes.push_back(mesh_json);
  }
  if (mesh_stats.empty()) {
    return InvalidMesh("no triangle primitive has " + source +
                       ": no texture coordinates to repack");
  }
  if (!moved.empty()) apply_material_remaps(&model, moved);
  Json stats = aggregate(mesh_stats);
  stats["asset"] = {{"meshes", model.meshes.size()},
                    {"primitives", n_prims},
                    {"repacked_primitives", n_repacked},
                    {"passed_through_primitives", n_pass},
                    {"source_texcoord", options.source_texcoord}};
  stats["meshes"] = meshes;
  return stats;
}

}  // namespace unfold::gltf
