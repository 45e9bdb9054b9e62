// The neutral scene message (scene_message.h): writer and the validating reader.
#include "unfold/scene/scene_message.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace unfold::scene {

const char* TextureSlotName(TextureSlot slot) {
  switch (slot) {
    case TextureSlot::kBaseColor:
      return "base_color";
    case TextureSlot::kNormal:
      return "normal";
    case TextureSlot::kEmissive:
      return "emissive";
    case TextureSlot::kMetallicRoughness:
      return "metallic_roughness";
    case TextureSlot::kOcclusion:
      return "occlusion";
  }
  return "unknown";
}

std::size_t Scene::num_triangles() const {
  std::size_t n = 0;
  for (const Mesh& m : meshes) n += m.num_triangles();
  return n;
}

std::size_t Scene::num_vertices() const {
  std::size_t n = 0;
  for (const Mesh& m : meshes) n += m.num_vertices();
  return n;
}

namespace {

constexpr char kMagic[8] = {'U', 'N', 'F', 'S', 'C', 'E', 'N', 'E'};
constexpr char kTrailer[8] = {'E', 'N', 'D', 'S', 'C', 'E', 'N', 'E'};
constexpr int kDroppedCounts = 8;

// ---- writing --------------------------------------------------------------------------------

void put_u32(std::string* out, uint32_t v) {
  const char b[4] = {static_cast<char>(v & 0xff), static_cast<char>((v >> 8) & 0xff),
                     static_cast<char>((v >> 16) & 0xff), static_cast<char>((v >> 24) & 0xff)};
  out->append(b, 4);
}
void put_i32(std::string* out, int32_t v) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  put_u32(out, u);
}
void put_f32(std::string* out, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  put_u32(out, u);
}
void put_str(std::string* out, const std::string& s) {
  put_u32(out, static_cast<uint32_t>(s.size()));
  out->append(s);
}
void put_floats(std::string* out, const std::vector<float>& v) {
  for (float f : v) put_f32(out, f);
}

std::array<uint32_t, kDroppedCounts> dropped_array(const Dropped& d) {
  return {d.animations,        d.skinned_meshes, d.cameras,  d.lights,
          d.point_line_meshes, d.uv_sets,        d.textures, d.morph_targets};
}

// ---- reading --------------------------------------------------------------------------------

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  std::size_t remaining() const { return bytes_.size() - at_; }
  std::size_t offset() const { return at_; }

  bool u8(uint8_t* v) {
    if (remaining() < 1) return false;
    *v = static_cast<uint8_t>(bytes_[at_++]);
    return true;
  }
  bool u32(uint32_t* v) {
    if (remaining() < 4) return false;
    const auto* p = reinterpret_cast<const unsigned char*>(bytes_.data() + at_);
    *v = uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
    at_ += 4;
    return true;
  }
  bool i32(int32_t* v) {
    uint32_t u;
    if (!u32(&u)) return false;
    std::memcpy(v, &u, 4);
    return true;
  }
  bool f32(float* f) {
    uint32_t u;
    if (!u32(&u)) return false;
    std::memcpy(f, &u, 4);
    return true;
  }
  // `count` floats; false when fewer than 4 * count bytes remain (checked before allocating).
  bool floats(std::size_t count, std::vector<float>* out) {
    if (count > remaining() / 4) return false;
    out->resize(count);
    for (std::size_t i = 0; i < count; ++i) f32(&(*out)[i]);
    return true;
  }
  bool u32s(std::size_t count, std::vector<uint32_t>* out) {
    if (count > remaining() / 4) return false;
    out->resize(count);
    for (std::size_t i = 0; i < count; ++i) u32(&(*out)[i]);
    return true;
  }
  bool bytes(std::size_t count, std::string* out) {
    if (count > remaining()) return false;
    out->assign(bytes_.data() + at_, count);
    at_ += count;
    return true;
  }
  bool tag(const char (&expected)[8]) {
    if (remaining() < 8 || std::memcmp(bytes_.data() + at_, expected, 8) != 0) return false;
    at_ += 8;
    return true;
  }

 private:
  std::string_view bytes_;
  std::size_t at_ = 0;
};

Status truncated(const Reader& r, const std::string& what) {
  return InvalidMesh("scene message: " + what + " runs past the end of the message (at byte " +
                     std::to_string(r.offset()) + ")");
}

bool all_finite(const std::vector<float>& v) {
  for (float f : v) {
    if (!std::isfinite(f)) return false;
  }
  return true;
}

Status read_string(Reader* r, const SceneLimits& limits, const std::string& what,
                   std::string* out) {
  uint32_t n;
  if (!r->u32(&n)) return truncated(*r, what);
  if (n > limits.max_string_bytes) {
    return InvalidMesh("scene message: " + what + " is " + std::to_string(n) +
                       " bytes, more than the limit of " + std::to_string(limits.max_string_bytes));
  }
  if (!r->bytes(n, out)) return truncated(*r, what);
  return Status::Ok();
}

Status read_material(Reader* r, const SceneLimits& limits, const std::string& what, Material* m) {
  if (Status s = read_string(r, limits, what + " name", &m->name); !s.ok()) return s;
  for (float& c : m->base_color) {
    if (!r->f32(&c)) return truncated(*r, what + " base colour");
  }
  for (int slot = 0; slot < kTextureSlots; ++slot) {
    const std::string tw =
        what + " " + TextureSlotName(static_cast<TextureSlot>(slot)) + " texture";
    Texture& t = m->textures[slot];
    uint8_t kind;
    if (!r->u8(&kind) || !r->u32(&t.uv_set)) return truncated(*r, tw);
    if (kind == 1) {
      if (Status s = read_string(r, limits, tw + " media type", &t.mime); !s.ok()) return s;
      uint32_t n;
      if (!r->u32(&n)) return truncated(*r, tw + " bytes");
      if (n == 0) return InvalidMesh("scene message: " + tw + " is embedded with no bytes");
      if (!r->bytes(n, &t.bytes)) return truncated(*r, tw + " bytes");
    } else if (kind == 2) {
      if (Status s = read_string(r, limits, tw + " file name", &t.file); !s.ok()) return s;
      if (t.file.empty()) return InvalidMesh("scene message: " + tw + " names an empty file");
    } else if (kind != 0) {
      return InvalidMesh("scene message: " + tw + " has unknown kind " + std::to_string(kind));
    }
  }
  return Status::Ok();
}

Status read_mesh(Reader* r, const SceneLimits& limits, const std::string& what, Mesh* m,
                 std::size_t* total_vertices, std::size_t* total_triangles) {
  if (Status s = read_string(r, limits, what + " name", &m->name); !s.ok()) return s;
  uint32_t vertices, triangles, sets;
  uint8_t flags;
  if (!r->i32(&m->material) || !r->u32(&vertices) || !r->u32(&triangles) || !r->u32(&sets) ||
      !r->u8(&flags)) {
    return truncated(*r, what + " header");
  }
  if (sets > limits.max_uv_sets) {
    return InvalidMesh("scene message: " + what + " has " + std::to_string(sets) +
                       " UV sets, more than " + std::to_string(limits.max_uv_sets));
  }
  if (flags & ~uint8_t{3}) return InvalidMesh("scene message: " + what + " has unknown flags");
  *total_vertices += vertices;
  *total_triangles += triangles;
  if (*total_vertices > limits.max_vertices) {
    return InvalidMesh("scene message: more than " + std::to_string(limits.max_vertices) +
                       " vertices");
  }
  if (*total_triangles > limits.max_triangles) {
    return InvalidMesh("scene message: more than " + std::to_string(limits.max_triangles) +
                       " triangles");
  }
  const std::size_t v = vertices;
  if (!r->floats(3 * v, &m->positions)) return truncated(*r, what + " positions");
  if ((flags & 1) && !r->floats(3 * v, &m->normals)) return truncated(*r, what + " normals");
  if ((flags & 2) && !r->floats(4 * v, &m->colors)) return truncated(*r, what + " colours");
  // Each set needs 8 bytes a vertex: the count of sets times that must fit before any is made.
  if (sets > 0 && v > 0 && sets > r->remaining() / (8 * v)) return truncated(*r, what + " UV sets");
  m->uv_sets.resize(sets);
  for (uint32_t s = 0; s < sets; ++s) {
    if (!r->floats(2 * v, &m->uv_sets[s]))
      return truncated(*r, what + " UV set " + std::to_string(s));
  }
  if (!r->u32s(3 * std::size_t{triangles}, &m->indices)) return truncated(*r, what + " indices");
  return Status::Ok();
}

Status read_node(Reader* r, const SceneLimits& limits, const std::string& what, Node* n) {
  if (Status s = read_string(r, limits, what + " name", &n->name); !s.ok()) return s;
  if (!r->i32(&n->parent)) return truncated(*r, what + " parent");
  for (float& f : n->matrix) {
    if (!r->f32(&f)) return truncated(*r, what + " matrix");
  }
  uint32_t count;
  if (!r->u32(&count)) return truncated(*r, what + " mesh count");
  if (!r->u32s(count, &n->meshes)) return truncated(*r, what + " meshes");
  return Status::Ok();
}

// Minimum bytes an element takes in the message: a count is refused when that many elements
// could not fit in what remains, before the vector is sized.
constexpr std::size_t kMinMaterialBytes = 4 + 16 + kTextureSlots * 5;
constexpr std::size_t kMinMeshBytes = 4 + 4 + 12 + 1;
constexpr std::size_t kMinNodeBytes = 4 + 4 + 64 + 4;
constexpr std::size_t kMinNoteBytes = 4;

}  // namespace

std::string encode_scene_message(const Scene& scene, uint32_t flags) {
  std::string out(kMagic, 8);
  put_u32(&out, kSceneMessageVersion);
  put_u32(&out, flags);
  put_u32(&out, static_cast<uint32_t>(scene.materials.size()));
  put_u32(&out, static_cast<uint32_t>(scene.meshes.size()));
  put_u32(&out, static_cast<uint32_t>(scene.nodes.size()));
  put_u32(&out, static_cast<uint32_t>(scene.notes.size()));
  for (uint32_t d : dropped_array(scene.dropped)) put_u32(&out, d);
  for (const Material& m : scene.materials) {
    put_str(&out, m.name);
    for (float c : m.base_color) put_f32(&out, c);
    for (const Texture& t : m.textures) {
      const uint8_t kind = !t.bytes.empty() ? 1 : !t.file.empty() ? 2 : 0;
      out.push_back(static_cast<char>(kind));
      put_u32(&out, t.uv_set);
      if (kind == 1) {
        put_str(&out, t.mime);
        put_str(&out, t.bytes);
      } else if (kind == 2) {
        put_str(&out, t.file);
      }
    }
  }
  for (const Mesh& m : scene.meshes) {
    put_str(&out, m.name);
    put_i32(&out, m.material);
    put_u32(&out, static_cast<uint32_t>(m.num_vertices()));
    put_u32(&out, static_cast<uint32_t>(m.num_triangles()));
    put_u32(&out, static_cast<uint32_t>(m.uv_sets.size()));
    const bool normals = !m.normals.empty(), colors = !m.colors.empty();
    out.push_back(static_cast<char>((normals ? 1 : 0) | (colors ? 2 : 0)));
    put_floats(&out, m.positions);
    if (normals) put_floats(&out, m.normals);
    if (colors) put_floats(&out, m.colors);
    for (const auto& set : m.uv_sets) put_floats(&out, set);
    for (uint32_t i : m.indices) put_u32(&out, i);
  }
  for (const Node& n : scene.nodes) {
    put_str(&out, n.name);
    put_i32(&out, n.parent);
    for (float f : n.matrix) put_f32(&out, f);
    put_u32(&out, static_cast<uint32_t>(n.meshes.size()));
    for (uint32_t m : n.meshes) put_u32(&out, m);
  }
  for (const std::string& note : scene.notes) put_str(&out, note);
  out.append(kTrailer, 8);
  return out;
}

Status validate_scene(const Scene& scene, const SceneLimits& limits) {
  if (scene.materials.size() > limits.max_materials || scene.meshes.size() > limits.max_meshes ||
      scene.nodes.size() > limits.max_nodes || scene.notes.size() > limits.max_notes) {
    return InvalidMesh("scene: more materials, meshes, nodes or notes than the limits allow");
  }
  if (scene.num_vertices() > limits.max_vertices) {
    return InvalidMesh("scene: more than " + std::to_string(limits.max_vertices) + " vertices");
  }
  if (scene.num_triangles() > limits.max_triangles) {
    return InvalidMesh("scene: more than " + std::to_string(limits.max_triangles) + " triangles");
  }
  for (std::size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& m = scene.materials[i];
    for (float c : m.base_color) {
      if (!std::isfinite(c) || c < 0 || c > 1) {
        return InvalidMesh("scene: material " + std::to_string(i) +
                           " has a base colour component outside [0,1]");
      }
    }
    for (int slot = 0; slot < kTextureSlots; ++slot) {
      if (m.textures[slot].uv_set >= limits.max_uv_sets) {
        return InvalidMesh("scene: material " + std::to_string(i) + " " +
                           TextureSlotName(static_cast<TextureSlot>(slot)) +
                           " texture samples UV set " + std::to_string(m.textures[slot].uv_set));
      }
    }
  }
  for (std::size_t i = 0; i < scene.meshes.size(); ++i) {
    const Mesh& m = scene.meshes[i];
    const std::string what = "scene: mesh " + std::to_string(i);
    const std::size_t v = m.num_vertices();
    if (m.positions.size() != 3 * v || m.indices.size() % 3 != 0) {
      return InvalidMesh(what + " has a partial vertex or triangle");
    }
    if (!m.normals.empty() && m.normals.size() != 3 * v)
      return InvalidMesh(what + ": normals do not match the vertices");
    if (!m.colors.empty() && m.colors.size() != 4 * v)
      return InvalidMesh(what + ": colours do not match the vertices");
    if (m.uv_sets.size() > limits.max_uv_sets) return InvalidMesh(what + " has too many UV sets");
    for (const auto& set : m.uv_sets) {
      if (set.size() != 2 * v) return InvalidMesh(what + ": a UV set does not match the vertices");
      if (!all_finite(set)) return InvalidMesh(what + " has a UV that is not finite");
    }
    if (!all_finite(m.positions)) return InvalidMesh(what + " has a position that is not finite");
    if (!all_finite(m.normals)) return InvalidMesh(what + " has a normal that is not finite");
    if (!all_finite(m.colors)) return InvalidMesh(what + " has a colour that is not finite");
    for (std::size_t k = 0; k < m.indices.size(); ++k) {
      if (m.indices[k] >= v) {
        return InvalidMesh(what + ": index " + std::to_string(m.indices[k]) + " of triangle " +
                           std::to_string(k / 3) + " is not below the " + std::to_string(v) +
                           " vertices");
      }
    }
    if (m.material < -1 ||
        (m.material >= 0 && static_cast<std::size_t>(m.material) >= scene.materials.size())) {
      return InvalidMesh(what + " names material " + std::to_string(m.material) + " of " +
                         std::to_string(scene.materials.size()));
    }
  }
  const std::size_t n = scene.nodes.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Node& node = scene.nodes[i];
    const std::string what = "scene: node " + std::to_string(i);
    if (node.parent < -1 || (node.parent >= 0 && static_cast<std::size_t>(node.parent) >= n)) {
      return InvalidMesh(what + " names parent " + std::to_string(node.parent) + " of " +
                         std::to_string(n) + " nodes");
    }
    if (node.parent == static_cast<int32_t>(i)) return InvalidMesh(what + " is its own parent");
    if (!all_finite(std::vector<float>(node.matrix.begin(), node.matrix.end()))) {
      return InvalidMesh(what + " has a matrix entry that is not finite");
    }
    for (uint32_t m : node.meshes) {
      if (m >= scene.meshes.size()) {
        return InvalidMesh(what + " names mesh " + std::to_string(m) + " of " +
                           std::to_string(scene.meshes.size()));
      }
    }
  }
  // Acyclic parent links: walk up from each node, marking the nodes known to reach a root
  // (0 unknown, 1 on the current walk, 2 reaches a root). Linear over all walks.
  std::vector<uint8_t> state(n, 0);
  std::vector<std::size_t> walk;
  for (std::size_t i = 0; i < n; ++i) {
    walk.clear();
    std::size_t at = i;
    while (true) {
      if (state[at] == 2) break;
      if (state[at] == 1) {
        return InvalidMesh("scene: the parent links of node " + std::to_string(at) +
                           " form a cycle");
      }
      state[at] = 1;
      walk.push_back(at);
      const int32_t p = scene.nodes[at].parent;
      if (p < 0) break;
      at = static_cast<std::size_t>(p);
    }
    for (std::size_t w : walk) state[w] = 2;
  }
  for (const std::string& note : scene.notes) {
    if (note.size() > limits.max_string_bytes) return InvalidMesh("scene: a note is too long");
  }
  return Status::Ok();
}

StatusOr<Scene> decode_scene_message(std::string_view bytes, const SceneLimits& limits,
                                     uint32_t* flags_out) {
  if (bytes.size() > limits.max_message_bytes) {
    return InvalidMesh("scene message: " + std::to_string(bytes.size()) +
                       " bytes, more than the limit of " +
                       std::to_string(limits.max_message_bytes));
  }
  Reader r(bytes);
  if (!r.tag(kMagic)) return InvalidMesh("scene message: no 'UNFSCENE' magic at the start");
  uint32_t version, flags, materials, meshes, nodes, notes;
  if (!r.u32(&version)) return truncated(r, "the header");
  if (version != kSceneMessageVersion) {
    return InvalidMesh("scene message: version " + std::to_string(version) + ", expected " +
                       std::to_string(kSceneMessageVersion));
  }
  if (!r.u32(&flags) || !r.u32(&materials) || !r.u32(&meshes) || !r.u32(&nodes) || !r.u32(&notes)) {
    return truncated(r, "the header");
  }
  if (flags & ~kSceneFlagNetworkIsolated) return InvalidMesh("scene message: unknown header flags");
  std::array<uint32_t, kDroppedCounts> dropped{};
  for (uint32_t& d : dropped) {
    if (!r.u32(&d)) return truncated(r, "the dropped counts");
  }
  if (materials > limits.max_materials)
    return InvalidMesh("scene message: " + std::to_string(materials) + " materials, more than " +
                       std::to_string(limits.max_materials));
  if (meshes > limits.max_meshes)
    return InvalidMesh("scene message: " + std::to_string(meshes) + " meshes, more than " +
                       std::to_string(limits.max_meshes));
  if (nodes > limits.max_nodes)
    return InvalidMesh("scene message: " + std::to_string(nodes) + " nodes, more than " +
                       std::to_string(limits.max_nodes));
  if (notes > limits.max_notes)
    return InvalidMesh("scene message: " + std::to_string(notes) + " notes, more than " +
                       std::to_string(limits.max_notes));
  // Every element takes some bytes: counts that cannot fit are refused before anything is sized.
  const std::size_t least =
      std::size_t{materials} * kMinMaterialBytes + std::size_t{meshes} * kMinMeshBytes +
      std::size_t{nodes} * kMinNodeBytes + std::size_t{notes} * kMinNoteBytes + 8;
  if (least > r.remaining()) return truncated(r, "the counts of the header");

  Scene scene;
  scene.dropped = Dropped{dropped[0], dropped[1], dropped[2], dropped[3],
                          dropped[4], dropped[5], dropped[6], dropped[7]};
  scene.materials.resize(materials);
  for (uint32_t i = 0; i < materials; ++i) {
    if (Status s = read_material(&r, limits, "material " + std::to_string(i), &scene.materials[i]);
        !s.ok())
      return s;
  }
  scene.meshes.resize(meshes);
  std::size_t total_vertices = 0, total_triangles = 0;
  for (uint32_t i = 0; i < meshes; ++i) {
    if (Status s = read_mesh(&r, limits, "mesh " + std::to_string(i), &scene.meshes[i],
                             &total_vertices, &total_triangles);
        !s.ok())
      return s;
  }
  scene.nodes.resize(nodes);
  for (uint32_t i = 0; i < nodes; ++i) {
    if (Status s = read_node(&r, limits, "node " + std::to_string(i), &scene.nodes[i]); !s.ok())
      return s;
  }
  scene.notes.resize(notes);
  for (uint32_t i = 0; i < notes; ++i) {
    if (Status s = read_string(&r, limits, "note " + std::to_string(i), &scene.notes[i]); !s.ok())
      return s;
  }
  if (!r.tag(kTrailer)) return InvalidMesh("scene message: no 'ENDSCENE' trailer after the notes");
  if (r.remaining() != 0) {
    return InvalidMesh("scene message: " + std::to_string(r.remaining()) +
                       " bytes after the trailer");
  }
  if (Status s = validate_scene(scene, limits); !s.ok()) return s;
  if (flags_out != nullptr) *flags_out = flags;
  return scene;
}

}  // namespace unfold::scene
