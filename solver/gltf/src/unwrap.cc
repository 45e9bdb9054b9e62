// Unwrapping an asset: per glTF mesh, its triangle primitives (TRIANGLES / STRIP / FAN, indexed
// or not) are expanded to triangle lists, welded by exact position (glTF duplicates vertices at
// normal and UV seams), parameterized once, and written back: each output vertex keeps the
// input vertex it came from (xref, as in xatlas), every attribute and morph target is copied
// through that map, and the new UVs go to the first free TEXCOORD_n (or TEXCOORD_0 with
// `overwrite`), with v measured from the top (glTF convention).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "model.h"
#include "unwrap_parts.h"
#include "unfold/atlas.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/options_json.h"
#include "unfold/layout_defects.h"
#include "unfold/metrics.h"
#include "unfold/unwrap_mesh.h"

namespace unfold::gltf {
namespace {

using Json = nlohmann::json;

}  // namespace

const char* mode_name(int mode) {
  switch (mode) {
    case TINYGLTF_MODE_POINTS: return "points";
    case TINYGLTF_MODE_LINE: return "lines";
    case TINYGLTF_MODE_LINE_LOOP: return "line_loop";
    case TINYGLTF_MODE_LINE_STRIP: return "line_strip";
    case TINYGLTF_MODE_TRIANGLES: return "triangles";
    case TINYGLTF_MODE_TRIANGLE_STRIP: return "triangle_strip";
    case TINYGLTF_MODE_TRIANGLE_FAN: return "triangle_fan";
    default: return "unknown";
  }
}

// Triangle list of a primitive (glTF 2.0 §3.7.2.1: strips alternate winding, fans share the
// first vertex). Triangles that repeat an index (strip restarts) are dropped.
Status collect(const tinygltf::Model& model, int m, int p, TrianglePrim* out) {
  const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
  const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
  out->index = p;
  if (Status s = read_accessor(model, prim.attributes.at("POSITION"), what + " POSITION",
                               &out->positions);
      !s.ok()) {
    return s;
  }
  std::vector<uint32_t> order;
  if (prim.indices >= 0) {
    AccessorData idx;
    if (Status s = read_accessor(model, prim.indices, what + " indices", &idx); !s.ok()) return s;
    order.resize(idx.count);
    for (int i = 0; i < idx.count; ++i) order[i] = idx.get_uint(i, 0);
  } else {
    order.resize(out->positions.count);
    for (int i = 0; i < out->positions.count; ++i) order[i] = static_cast<uint32_t>(i);
  }
  auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (a == b || b == c || a == c) return;
    out->corners.insert(out->corners.end(), {a, b, c});
  };
  const std::size_t n = order.size();
  if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
    for (std::size_t i = 0; i + 2 < n; i += 3) add(order[i], order[i + 1], order[i + 2]);
  } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (std::size_t i = 0; i + 2 < n; ++i) {
      if (i % 2 == 0) {
        add(order[i], order[i + 1], order[i + 2]);
      } else {
        add(order[i + 1], order[i], order[i + 2]);
      }
    }
  } else {
    for (std::size_t i = 1; i + 1 < n; ++i) add(order[0], order[i], order[i + 1]);
  }
  return Status::Ok();
}

namespace {

// One welded surface made of some triangle primitives of a mesh, and its layout: one chart
// (a disc, UVs per welded vertex) or an atlas of charts (wedge UVs, split along the seams).
struct Surface {
  PolygonMesh mesh;                              // welded vertices, non-collapsed triangles
  std::vector<std::vector<int>> weld;            // per member: input vertex -> welded vertex
  std::vector<std::vector<std::array<int, 3>>> faces;  // per member: its solver triangles
  std::vector<std::vector<int>> first_face;      // per member, per input triangle: its surface face or -1
  Parameterization result;
  std::optional<Atlas> atlas;                    // set when the surface is not a disc
  std::vector<Vec2d> texcoord;                   // per UV: in [0,1]^2, v from the top
  std::vector<Vec2d> written_uv;                 // disc: the UVs as written (float), v up
  int quantization_fixes = 0;                    // disc: corners round_to_stored_grid moved
  std::vector<std::vector<int>> corner_uv;       // per member, per input corner: index into texcoord
};

Status solve_surface(const std::vector<const TrianglePrim*>& members,
                     const UnwrapOptions& options, Surface* out) {
  std::map<std::array<double, 3>, int> by_position;
  // Welding (a map over every corner) reports validating; cancellable per corner.
  ProgressTicker welding(options.progress, Stage::kValidating);
  if (!welding.begin()) return Cancelled("cancelled while welding");
  out->weld.resize(members.size());
  out->faces.resize(members.size());
  out->first_face.resize(members.size());
  for (std::size_t k = 0; k < members.size(); ++k) {
    const TrianglePrim& tp = *members[k];
    std::vector<int>& weld = out->weld[k];
    weld.assign(tp.positions.count, -1);
    for (uint32_t v : tp.corners) {
      if (!welding.tick()) return Cancelled("cancelled while welding");
      if (weld[v] >= 0) continue;
      const std::array<double, 3> key = {tp.positions.get(v, 0), tp.positions.get(v, 1),
                                         tp.positions.get(v, 2)};
      auto [it, inserted] = by_position.emplace(key, static_cast<int>(out->mesh.positions.size()));
      if (inserted) out->mesh.positions.push_back({key[0], key[1], key[2]});
      weld[v] = it->second;
    }
    out->first_face[k].assign(tp.corners.size() / 3, -1);
    for (std::size_t t = 0; t + 2 < tp.corners.size(); t += 3) {
      const std::array<int, 3> f = {weld[tp.corners[t]], weld[tp.corners[t + 1]],
                                    weld[tp.corners[t + 2]]};
      if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;  // collapsed by welding
      out->first_face[k][t / 3] = static_cast<int>(out->mesh.num_faces());
      out->mesh.add_face({f[0], f[1], f[2]});
      out->faces[k].push_back(f);
    }
  }
  // A disc keeps its one chart; a mesh that is not one (or a disc whose chart folds) becomes an
  // atlas of disc charts, as for OBJ input (unwrap_mesh.h); seams split the output vertices below.
  StatusOr<MeshUnwrap> unwrapped =
      unwrap_mesh(out->mesh, options.parameterize, options.atlas, options.progress);
  if (!unwrapped.ok()) return unwrapped.status();
  if (unwrapped->atlas) {
    out->atlas = std::move(*unwrapped->atlas);
    const Atlas& a = *out->atlas;
    out->result.summary = a.summary;
    out->result.metrics = a.metrics;
    // The atlas's UVs lie on the stored grid (round_to_stored_grid): as 32-bit floats, v from
    // the top, they are exactly the UVs its stats were measured on.
    out->texcoord.resize(a.uv.size());
    for (std::size_t i = 0; i < a.uv.size(); ++i) out->texcoord[i] = {a.uv[i][0], 1.0 - a.uv[i][1]};
    std::vector<int> any_uv(out->mesh.num_vertices(), -1);
    for (std::size_t i = 0; i < a.uv.size(); ++i)
      if (any_uv[a.uv_vertex[i]] < 0) any_uv[a.uv_vertex[i]] = static_cast<int>(i);
    out->corner_uv.resize(members.size());
    for (std::size_t k = 0; k < members.size(); ++k) {
      const TrianglePrim& tp = *members[k];
      std::vector<int>& cu = out->corner_uv[k];
      cu.assign(tp.corners.size(), -1);
      for (std::size_t c = 0; c < tp.corners.size(); ++c) {
        const int face = out->first_face[k][c / 3];
        const int s = out->weld[k][tp.corners[c]];
        cu[c] = face >= 0 ? a.corner_uv[3 * face + c % 3] : any_uv[s];
        if (cu[c] < 0) return SolverFailed("a welded vertex got no texture coordinate");
      }
    }
    return Status::Ok();
  }
  out->result = std::move(*unwrapped->disc);
  const auto& uv = out->result.uv;
  if (uv.size() != out->mesh.num_vertices()) {
    return SolverFailed("the solver returned the wrong number of texture coordinates");
  }
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  for (const auto& face : out->faces) {
    for (const auto& f : face) {
      for (int v : f) {
        for (int c = 0; c < 2; ++c) {
          if (!std::isfinite(uv[v][c])) return SolverFailed("the solver returned non-finite UVs");
          lo[c] = std::min(lo[c], uv[v][c]);
          hi[c] = std::max(hi[c], uv[v][c]);
        }
      }
    }
  }
  const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  const double scale = extent > 0 ? 1.0 / extent : 1.0;
  // In [0,1]^2, rounded to the stored grid, and the metrics measured there: the float UVs of the
  // file (the solver's own metrics describe its doubles, where a sliver may turn the other way).
  std::vector<Vec2d> stored(uv.size(), Vec2d{0, 0});
  for (std::size_t v = 0; v < uv.size(); ++v) {
    if (!std::isfinite(uv[v][0]) || !std::isfinite(uv[v][1])) continue;  // isolated
    stored[v] = {(uv[v][0] - lo[0]) * scale, (uv[v][1] - lo[1]) * scale};
  }
  out->quantization_fixes = round_to_stored_grid(out->mesh, &stored);
  out->result.metrics = metrics_as_stored(out->mesh, stored);
  out->written_uv = stored;
  out->texcoord.resize(uv.size());
  for (std::size_t v = 0; v < uv.size(); ++v) out->texcoord[v] = {stored[v][0], 1.0 - stored[v][1]};
  out->corner_uv.resize(members.size());
  for (std::size_t k = 0; k < members.size(); ++k) {
    out->corner_uv[k].resize(members[k]->corners.size());
    for (std::size_t c = 0; c < members[k]->corners.size(); ++c)
      out->corner_uv[k][c] = out->weld[k][members[k]->corners[c]];
  }
  return Status::Ok();
}

bool has_float_bounds(const tinygltf::Accessor& a) {
  return !a.minValues.empty() && a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
}

AccessorData gather(const AccessorData& src, const std::vector<uint32_t>& xref) {
  AccessorData out = src;
  out.count = static_cast<int>(xref.size());
  const std::size_t e = src.element_size();
  out.bytes.assign(e * xref.size(), 0);
  for (std::size_t i = 0; i < xref.size(); ++i) {
    std::copy_n(src.bytes.begin() + xref[i] * e, e, out.bytes.begin() + i * e);
  }
  return out;
}

}  // namespace

int first_free_texcoord(const std::map<std::string, int>& attributes, int skip) {
  for (int n = 0;; ++n) {
    if (n != skip && !attributes.count("TEXCOORD_" + std::to_string(n))) return n;
  }
}

namespace {

// Rewrites primitive `member` of `surface` with the new UVs. Returns the TEXCOORD slot used;
// *moved_from0 gets the slot the old TEXCOORD_0 moved to (overwrite), else -1.
StatusOr<int> write_back(tinygltf::Model* model, int m, const TrianglePrim& tp,
                         const Surface& surface, std::size_t member, bool overwrite,
                         int* moved_from0, ProgressTicker* ticker) {
  *moved_from0 = -1;
  const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(tp.index);
  // Output vertices, keyed by (input vertex, UV) so that a seam splits them.
  std::map<std::pair<uint32_t, int>, uint32_t> out_of;
  std::vector<uint32_t> xref;
  std::vector<int> solver_vertex;  // the UV of each output vertex
  std::vector<uint32_t> indices(tp.corners.size());
  for (std::size_t c = 0; c < tp.corners.size(); ++c) {
    if (!ticker->tick()) return Cancelled("cancelled while encoding");
    const uint32_t v = tp.corners[c];
    const int s = surface.corner_uv[member][c];
    auto [it, inserted] = out_of.emplace(std::make_pair(v, s), static_cast<uint32_t>(xref.size()));
    if (inserted) {
      xref.push_back(v);
      solver_vertex.push_back(s);
    }
    indices[c] = it->second;
  }

  tinygltf::Primitive old = model->meshes[m].primitives[tp.index];
  std::map<std::string, int> attributes;
  for (const auto& [name, accessor] : old.attributes) {
    AccessorData data;
    if (Status s = read_accessor(*model, accessor, what + " " + name, &data); !s.ok()) return s;
    const int type = model->accessors[accessor].type;
    const bool bounds = name == "POSITION" || has_float_bounds(model->accessors[accessor]);
    std::string out_name = name;
    if (overwrite && name == "TEXCOORD_0") {
      *moved_from0 = first_free_texcoord(old.attributes, 0);
      out_name = "TEXCOORD_" + std::to_string(*moved_from0);
    }
    attributes[out_name] = add_accessor(model, gather(data, xref), type, true, bounds);
  }
  std::vector<std::map<std::string, int>> targets;
  for (const auto& target : old.targets) {
    std::map<std::string, int> t;
    for (const auto& [name, accessor] : target) {
      AccessorData data;
      if (Status s = read_accessor(*model, accessor, what + " target " + name, &data); !s.ok()) {
        return s;
      }
      const bool bounds = name == "POSITION" || has_float_bounds(model->accessors[accessor]);
      t[name] = add_accessor(model, gather(data, xref), model->accessors[accessor].type, true, bounds);
    }
    targets.push_back(std::move(t));
  }

  const int slot = overwrite ? 0 : first_free_texcoord(old.attributes, -1);
  AccessorData uv = make_accessor_data(xref.size(), 2, TINYGLTF_COMPONENT_TYPE_FLOAT);
  for (std::size_t i = 0; i < xref.size(); ++i) {
    const Vec2d& t = surface.texcoord[solver_vertex[i]];
    const float f[2] = {static_cast<float>(t[0]), static_cast<float>(t[1])};
    std::memcpy(uv.bytes.data() + i * 8, f, 8);
  }
  attributes["TEXCOORD_" + std::to_string(slot)] =
      add_accessor(model, uv, TINYGLTF_TYPE_VEC2, true, true);

  const bool wide = xref.size() > 65535;  // 65535 itself is the primitive-restart value
  AccessorData idx = make_accessor_data(
      indices.size(), 1,
      wide ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (wide) {
      std::memcpy(idx.bytes.data() + i * 4, &indices[i], 4);
    } else {
      const auto v = static_cast<uint16_t>(indices[i]);
      std::memcpy(idx.bytes.data() + i * 2, &v, 2);
    }
  }
  const int index_accessor = add_accessor(model, idx, TINYGLTF_TYPE_SCALAR, false, false);

  tinygltf::Primitive& prim = model->meshes[m].primitives[tp.index];
  prim.attributes = std::move(attributes);
  prim.targets = std::move(targets);
  prim.indices = index_accessor;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  return slot;
}

// ---- stats ----

Json empty_stats() {
  Parameterization none;
  Json j = stats_to_json(none);
  j["termination"] = "not_run";
  j["notes"] = Json::array({"no triangle primitive could be parameterized"});
  return j;
}

double num(const Json& j, const char* key) {
  auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : 0.0;
}

}  // namespace

Json without_timings(const Json& j) {
  if (j.is_object()) {
    Json out = Json::object();
    for (const auto& [k, v] : j.items())
      if (k != "time_ms") out[k] = without_timings(v);
    return out;
  }
  if (j.is_array()) {
    Json out = Json::array();
    for (const auto& v : j) out.push_back(without_timings(v));
    return out;
  }
  return j;
}

namespace {

// Whole-asset (or whole-mesh) stats from parts with the same keys: counts summed, means
// weighted by faces, maxima and percentiles as maxima, L2 stretch as a face-weighted RMS.
Json aggregate(const std::vector<Json>& parts) {
  if (parts.empty()) return empty_stats();
  if (parts.size() == 1) return parts[0];
  Json out = parts[0];
  double faces = 0;
  for (const Json& p : parts) faces += num(p, "faces");
  const double w = faces > 0 ? faces : 1;
  auto weighted = [&](const char* key) {
    double s = 0;
    for (const Json& p : parts) s += num(p, key) * num(p, "faces");
    out[key] = s / w;
  };
  auto maximum = [&](const char* key) {
    double s = 0;
    for (const Json& p : parts) s = std::max(s, num(p, key));
    out[key] = s;
  };
  auto sum = [&](const char* key) {
    double s = 0;
    for (const Json& p : parts) s += num(p, key);
    out[key] = static_cast<long long>(std::llround(s));
  };
  sum("faces");
  sum("vertices");
  bool any_atlas = false;
  for (const Json& p : parts) any_atlas = any_atlas || p.contains("charts");
  if (any_atlas) {
    // A disc part counts as one chart; each glTF mesh has its own atlas in [0,1]^2.
    double charts = 0;
    Json chart_stats = Json::array();
    for (const Json& p : parts) {
      charts += p.contains("charts") ? num(p, "charts") : 1.0;
      if (p.contains("chart_stats")) {
        for (const auto& c : p["chart_stats"]) chart_stats.push_back(c);
      }
    }
    out["charts"] = static_cast<long long>(std::llround(charts));
    weighted("seam_length_ratio");
    weighted("packing_efficiency");
    maximum("texel_density_spread");
    out["chart_stats"] = std::move(chart_stats);
  }
  sum("flipped_faces");
  sum("overlapping_faces");
  sum("quantization_fixes");
  sum("input_inconsistent_winding_faces");
  sum("iterations");
  sum("unknowns");
  for (const char* k : {"angle_error_mean_rad", "area_ratio_mean", "length_ratio_mean", "qc_mean"}) {
    weighted(k);
  }
  for (const char* k : {"angle_error_max_rad", "stretch_linf", "qc_p95"}) maximum(k);
  double l2 = 0;
  for (const Json& p : parts) l2 += num(p, "stretch_l2") * num(p, "stretch_l2") * num(p, "faces");
  out["stretch_l2"] = std::sqrt(l2 / w);
  Json energy = Json::object(), time = Json::object(), notes = Json::array();
  for (const Json& p : parts) {
    if (p.contains("energy") && p["energy"].is_object()) {
      for (const auto& [k, v] : p["energy"].items()) {
        energy[k] = energy.value(k, 0.0) + (v.is_number() ? v.get<double>() : 0.0);
      }
    }
    if (p.contains("time_ms") && p["time_ms"].is_object()) {
      for (const auto& [k, v] : p["time_ms"].items()) {
        time[k] = time.value(k, 0.0) + (v.is_number() ? v.get<double>() : 0.0);
      }
    }
    if (p.contains("notes") && p["notes"].is_array()) {
      for (const auto& n : p["notes"]) notes.push_back(n);
    }
  }
  out["energy"] = energy;
  out["time_ms"] = time;
  out["notes"] = notes;
  for (const char* k : {"termination", "algorithm", "initialization", "structure"}) {
    for (const Json& p : parts) {
      if (p.value(k, "") != parts[0].value(k, "")) out[k] = "mixed";
    }
  }
  return out;
}

// Overwrite mode: textures of the primitive's material that used TEXCOORD_0 now use the slot
// the old set moved to. A material shared with primitives that need a different mapping is
// cloned first. (Textures in material extensions are objects with an "index": their texCoord,
// 0 when absent, is remapped the same way.)
tinygltf::Value remap_extension_texcoords(const tinygltf::Value& v, int to) {
  if (v.IsObject()) {
    tinygltf::Value::Object o = v.Get<tinygltf::Value::Object>();
    const bool texture_info = o.count("index") > 0;
    for (auto& [k, child] : o) {
      if (k == "texCoord" && child.IsInt() && child.Get<int>() == 0) {
        child = tinygltf::Value(to);
      } else {
        child = remap_extension_texcoords(child, to);
      }
    }
    if (texture_info && !o.count("texCoord")) o["texCoord"] = tinygltf::Value(to);
    return tinygltf::Value(std::move(o));
  }
  if (v.IsArray()) {
    tinygltf::Value::Array a = v.Get<tinygltf::Value::Array>();
    for (auto& child : a) child = remap_extension_texcoords(child, to);
    return tinygltf::Value(std::move(a));
  }
  return v;
}

void remap_material(tinygltf::Material* mat, int to) {
  auto fix = [to](int* tc) {
    if (*tc == 0) *tc = to;
  };
  fix(&mat->pbrMetallicRoughness.baseColorTexture.texCoord);
  fix(&mat->pbrMetallicRoughness.metallicRoughnessTexture.texCoord);
  fix(&mat->normalTexture.texCoord);
  fix(&mat->occlusionTexture.texCoord);
  fix(&mat->emissiveTexture.texCoord);
  for (auto& [name, ext] : mat->extensions) ext = remap_extension_texcoords(ext, to);
}

}  // namespace

void apply_material_remaps(tinygltf::Model* model,
                           const std::map<std::pair<int, int>, int>& moved) {  // (m,p) -> slot
  // material -> the distinct targets its primitives need (-1: unchanged).
  std::map<int, std::set<int>> needs;
  for (std::size_t m = 0; m < model->meshes.size(); ++m) {
    for (std::size_t p = 0; p < model->meshes[m].primitives.size(); ++p) {
      const int mat = model->meshes[m].primitives[p].material;
      if (mat < 0 || mat >= int(model->materials.size())) continue;
      auto it = moved.find({int(m), int(p)});
      needs[mat].insert(it == moved.end() ? -1 : it->second);
    }
  }
  std::map<std::pair<int, int>, int> material_for;  // (material, slot) -> material index
  for (const auto& [mat, slots] : needs) {
    bool in_place = !slots.count(-1) && slots.size() == 1;
    for (int slot : slots) {
      if (slot < 0) continue;
      if (in_place) {
        remap_material(&model->materials[mat], slot);
        material_for[{mat, slot}] = mat;
      } else {
        tinygltf::Material copy = model->materials[mat];
        remap_material(&copy, slot);
        model->materials.push_back(std::move(copy));
        material_for[{mat, slot}] = static_cast<int>(model->materials.size()) - 1;
      }
    }
  }
  for (const auto& [mp, slot] : moved) {
    tinygltf::Primitive& prim = model->meshes[mp.first].primitives[mp.second];
    if (prim.material >= 0 && material_for.count({prim.material, slot})) {
      prim.material = material_for[{prim.material, slot}];
    }
  }
}

StatusOr<Json> unwrap_asset(Asset* asset, const UnwrapOptions& options) {
  if (options.bake && !options.overwrite) {
    return InvalidArgument("options.bake: needs \"overwrite\": true (the baked textures follow the new "
                           "UVs in TEXCOORD_0)");
  }
  if (options.bake_gutter < 0) return InvalidArgument("options.bake_gutter: must be >= 0");
  Asset::Impl& impl = asset->impl();
  tinygltf::Model& model = impl.model;
  Json meshes = Json::array();
  std::vector<Json> solved_stats;
  int n_prims = 0, n_param = 0, n_pass = 0;
  std::map<std::pair<int, int>, int> moved;

  for (int m = 0; m < int(model.meshes.size()); ++m) {
    Json mesh_json = {{"mesh", m}, {"name", model.meshes[m].name}};
    std::vector<TrianglePrim> prims;
    Json prim_json = Json::array();
    std::map<int, std::size_t> slot_of;  // primitive -> index in prim_json
    for (int p = 0; p < int(model.meshes[m].primitives.size()); ++p) {
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      ++n_prims;
      slot_of[p] = prim_json.size();
      Json pj = {{"primitive", p}, {"mode", mode_name(prim.mode)}};
      const bool triangles = prim.mode == TINYGLTF_MODE_TRIANGLES ||
                             prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
                             prim.mode == TINYGLTF_MODE_TRIANGLE_FAN;
      if (!triangles) {
        pj["status"] = "passed_through";
        pj["reason"] = std::string("not triangles (") + mode_name(prim.mode) + ")";
        ++n_pass;
      } else {
        TrianglePrim tp;
        if (Status s = collect(model, m, p, &tp); !s.ok()) return s;
        if (tp.corners.empty()) {
          pj["status"] = "passed_through";
          pj["reason"] = "no non-degenerate triangles";
          ++n_pass;
        } else {
          prims.push_back(std::move(tp));
        }
      }
      prim_json.push_back(pj);
    }

    // The whole mesh as one surface first; when that fails, each primitive on its own.
    std::vector<std::vector<const TrianglePrim*>> groups;
    if (!prims.empty()) {
      std::vector<const TrianglePrim*> all;
      for (const auto& tp : prims) all.push_back(&tp);
      groups.push_back(all);
    }
    std::vector<Json> mesh_parts;
    std::string whole_reason;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      Surface surface;
      const Status s = solve_surface(groups[g], options, &surface);
      if (s.code() == StatusCode::kCancelled) return s;
      if (!s.ok()) {
        if (g == 0 && groups[0].size() > 1) {
          whole_reason = s.ToString();
          for (const TrianglePrim* tp : groups[0]) groups.push_back({tp});
          continue;
        }
        for (const TrianglePrim* tp : groups[g]) {
          Json& pj = prim_json[slot_of[tp->index]];
          pj["status"] = "passed_through";
          pj["reason"] = s.ToString();
          ++n_pass;
        }
        continue;
      }
      mesh_parts.push_back(surface.atlas ? atlas_stats_to_json(*surface.atlas)
                                         : stats_to_json(surface.result));
      if (!surface.atlas) mesh_parts.back()["quantization_fixes"] = surface.quantization_fixes;
      for (std::size_t k = 0; k < groups[g].size(); ++k) {
        const TrianglePrim& tp = *groups[g][k];
        int from0 = -1;
        ProgressTicker encoding(options.progress, Stage::kEncoding);
        if (!encoding.begin()) return Cancelled("cancelled while encoding");
        StatusOr<int> slot = write_back(&model, m, tp, surface, k, options.overwrite, &from0, &encoding);
        if (!slot.ok()) return slot.status();
        if (from0 >= 0) moved[{m, tp.index}] = from0;
        PolygonMesh sub;
        Parameterization part;
        part.summary = surface.result.summary;
        if (surface.atlas) {
          // The member's triangles on the mesh split along the seams (one vertex per UV).
          const Atlas& a = *surface.atlas;
          sub.positions.resize(a.uv.size());
          for (std::size_t i = 0; i < a.uv.size(); ++i) sub.positions[i] = surface.mesh.positions[a.uv_vertex[i]];
          for (int face : surface.first_face[k]) {
            if (face < 0) continue;
            sub.add_face({a.corner_uv[3 * face], a.corner_uv[3 * face + 1], a.corner_uv[3 * face + 2]});
          }
          part.metrics = metrics_as_stored(sub, a.uv);
        } else {
          sub.positions = surface.mesh.positions;
          for (const auto& f : surface.faces[k]) sub.add_face({f[0], f[1], f[2]});
          part.metrics = metrics_as_stored(sub, surface.written_uv);
        }
        Json& pj = prim_json[slot_of[tp.index]];
        pj["status"] = "parameterized";
        pj["texcoord"] = *slot;
        pj["texcoord_attribute"] = "TEXCOORD_" + std::to_string(*slot);
        if (from0 >= 0) pj["old_texcoord_0_moved_to"] = from0;
        if (groups[g].size() > 1) pj["welded_with_mesh"] = true;
        pj["stats"] = stats_to_json(part);
        if (surface.atlas) pj["stats"]["charts"] = surface.atlas->charts;
        ++n_param;
      }
    }

    int done = 0;
    for (const auto& pj : prim_json) done += pj.value("status", "") == "parameterized";
    mesh_json["status"] = done == 0 ? "passed_through"
                          : done == static_cast<int>(prim_json.size()) ? "parameterized"
                                                                       : "partial";
    if (!whole_reason.empty()) mesh_json["whole_mesh_reason"] = whole_reason;
    if (!mesh_parts.empty()) {
      mesh_json["stats"] = aggregate(mesh_parts);
      solved_stats.insert(solved_stats.end(), mesh_parts.begin(), mesh_parts.end());
    }
    mesh_json["primitives"] = prim_json;
    meshes.push_back(mesh_json);

    if (done > 0) {
      // The stats travel in the asset without their timings: the same input and options give
      // the same bytes on every run (the stats JSON printed beside keeps them).
      Json extras = {{"method", "generalized discrete conformal map (Cartade et al. 2013)"},
                     {"preset", options.preset},
                     {"stats", without_timings(mesh_json["stats"])},
                     {"primitives", without_timings(prim_json)}};
      impl.mesh_extras[m] = extras.dump(-1, ' ', false, Json::error_handler_t::replace);
    }
  }
  if (!moved.empty()) apply_material_remaps(&model, moved);
  Json bake;
  if (options.bake) {
    StatusOr<Json> b = bake_textures(&impl, moved, options);
    if (!b.ok()) return b.status();
    bake = std::move(b).value();
  }

  Json stats = aggregate(solved_stats);
  stats["asset"] = {{"meshes", model.meshes.size()},
                    {"primitives", n_prims},
                    {"parameterized_primitives", n_param},
                    {"passed_through_primitives", n_pass},
                    {"draco_input", impl.had_draco},
                    {"preset", options.preset}};
  stats["meshes"] = meshes;
  if (options.bake) {
    stats["baked_textures"] = bake["baked_textures"];
    stats["bake_resolution"] = bake["bake_resolution"];
    for (const auto& n : bake["notes"]) stats["notes"].push_back(n);
    stats["bake"] = std::move(bake);
  }
  return stats;
}

}  // namespace unfold::gltf

namespace unfold::gltf {

void restate_written_stats(const WriteReport& report, Json* stats) {
  if (!stats->contains("meshes") || !(*stats)["meshes"].is_array()) return;
  long long flipped = 0, overlapping = 0, fixes = 0;
  bool any = false;
  for (Json& mj : (*stats)["meshes"]) {
    if (!mj.contains("stats")) continue;
    Json& ms = mj["stats"];
    auto it = report.meshes.find(mj.value("mesh", -1));
    if (it != report.meshes.end()) {
      ms["flipped_faces"] = it->second.flipped_faces;
      ms["overlapping_faces"] = it->second.overlapping_faces;
      ms["quantization_fixes"] = ms.value("quantization_fixes", 0) + it->second.quantization_fixes;
      if (it->second.draco_texcoord_bits > 0) ms["draco_texcoord_bits"] = it->second.draco_texcoord_bits;
    }
    any = true;
    flipped += ms.value("flipped_faces", 0);
    overlapping += ms.value("overlapping_faces", 0);
    fixes += ms.value("quantization_fixes", 0);
  }
  if (!any) return;
  (*stats)["flipped_faces"] = flipped;
  (*stats)["overlapping_faces"] = overlapping;
  (*stats)["quantization_fixes"] = fixes;
}

StatusOr<std::vector<UnwrappedPrimitive>> unwrapped_primitives(const Asset& asset,
                                                               const Json& stats) {
  const tinygltf::Model& model = asset.impl().model;
  std::vector<UnwrappedPrimitive> out;
  const auto meshes = stats.find("meshes");
  if (meshes == stats.end() || !meshes->is_array()) return out;
  for (const Json& mj : *meshes) {
    const int m = mj.value("mesh", -1);
    if (m < 0 || m >= int(model.meshes.size()) || !mj.contains("primitives")) continue;
    for (const Json& pj : mj["primitives"]) {
      if (pj.value("status", "") != "parameterized") continue;
      const int p = pj.value("primitive", -1);
      const int slot = pj.value("texcoord", -1);
      if (p < 0 || p >= int(model.meshes[m].primitives.size()) || slot < 0) continue;
      const tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      auto pos = prim.attributes.find("POSITION");
      auto tex = prim.attributes.find("TEXCOORD_" + std::to_string(slot));
      if (pos == prim.attributes.end() || tex == prim.attributes.end() || prim.indices < 0) {
        return InvalidMesh(what + ": the parameterized primitive lost its attributes");
      }
      AccessorData pd, td, id;
      if (Status s = read_accessor(model, pos->second, what + " POSITION", &pd); !s.ok()) return s;
      if (Status s = read_accessor(model, tex->second, what + " TEXCOORD", &td); !s.ok()) return s;
      if (Status s = read_accessor(model, prim.indices, what + " indices", &id); !s.ok()) return s;
      if (pd.count != td.count || pd.components != 3 || td.components != 2) {
        return InvalidMesh(what + ": POSITION and TEXCOORD do not match");
      }
      UnwrappedPrimitive u;
      u.mesh = m;
      u.primitive = p;
      u.mesh_name = model.meshes[m].name;
      u.positions.resize(static_cast<std::size_t>(pd.count));
      u.texcoords.resize(static_cast<std::size_t>(td.count));
      for (int i = 0; i < pd.count; ++i) {
        u.positions[i] = {pd.get(i, 0), pd.get(i, 1), pd.get(i, 2)};
        u.texcoords[i] = {td.get(i, 0), td.get(i, 1)};
      }
      for (int t = 0; t + 2 < id.count; t += 3) {
        std::array<int, 3> tri{};
        for (int c = 0; c < 3; ++c) {
          const uint32_t v = id.get_uint(t + c, 0);
          if (v >= static_cast<uint32_t>(pd.count)) {
            return InvalidMesh(what + ": index " + std::to_string(v) + " out of range");
          }
          tri[c] = static_cast<int>(v);
        }
        u.triangles.push_back(tri);
      }
      out.push_back(std::move(u));
    }
  }
  return out;
}

}  // namespace unfold::gltf
