// MagicaVoxel .vox reader: a RIFF-like chunk tree (id, content size, children size), read with a
// bounds-checked cursor; models placed by the scene graph (nTRN / nGRP / nSHP) and merged.
#include <algorithm>
#include <climits>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "unfold/voxel/voxel_io.h"

namespace unfold::voxel {
namespace {

// A cursor over [begin, end) of the file; every read checks the bytes left.
class Cursor {
 public:
  Cursor(const std::string& bytes, std::size_t begin, std::size_t end) : bytes_(&bytes), pos_(begin), end_(end) {}
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return end_ - pos_; }
  bool read_u8(std::uint8_t* v) {
    if (left() < 1) return false;
    *v = static_cast<std::uint8_t>((*bytes_)[pos_++]);
    return true;
  }
  bool read_i32(std::int32_t* v) {
    if (left() < 4) return false;
    std::uint32_t u = 0;
    for (int k = 0; k < 4; ++k) u |= static_cast<std::uint32_t>(static_cast<std::uint8_t>((*bytes_)[pos_ + k])) << (8 * k);
    pos_ += 4;
    std::memcpy(v, &u, 4);
    return true;
  }
  bool read_id(std::string* id) {
    if (left() < 4) return false;
    *id = bytes_->substr(pos_, 4);
    pos_ += 4;
    return true;
  }
  bool read_string(std::string* s) {
    std::int32_t n = 0;
    if (!read_i32(&n) || n < 0 || static_cast<std::size_t>(n) > left()) return false;
    *s = bytes_->substr(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return true;
  }
  bool read_dict(std::map<std::string, std::string>* d) {
    std::int32_t n = 0;
    if (!read_i32(&n) || n < 0 || static_cast<std::size_t>(n) > left() / 8) return false;
    for (std::int32_t k = 0; k < n; ++k) {
      std::string key, value;
      if (!read_string(&key) || !read_string(&value)) return false;
      (*d)[key] = value;
    }
    return true;
  }

 private:
  const std::string* bytes_;
  std::size_t pos_, end_;
};

Status bad(const std::string& what, std::size_t offset) {
  return InvalidMesh("vox: " + what + " (at byte " + std::to_string(offset) + ")");
}

std::string printable(const std::string& id) {
  std::string out;
  for (char c : id) out += (c >= 32 && c < 127) ? c : '?';
  return out;
}

struct Model {
  std::array<int, 3> size{0, 0, 0};
  std::vector<std::array<std::uint8_t, 4>> voxels;  // x, y, z, colour index
};

struct Transform {
  std::array<std::array<int, 3>, 3> rot{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  std::array<int, 3> t{0, 0, 0};
};

struct Node {
  enum Kind { kTransform, kGroup, kShape } kind = kTransform;
  Transform frame;            // nTRN: first frame
  std::vector<int> children;  // nTRN: one child; nGRP: children; nSHP: model ids
};

// nTRN rotation byte: bits 0-1 the column of row 0's non-zero, bits 2-3 row 1's, bits 4/5/6
// the signs of rows 0/1/2 (row 2's column is the one left).
bool decode_rotation(int r, std::array<std::array<int, 3>, 3>* m) {
  const int c0 = r & 3, c1 = (r >> 2) & 3;
  if (c0 > 2 || c1 > 2 || c0 == c1) return false;
  const int c2 = 3 - c0 - c1;
  *m = {};
  (*m)[0][c0] = (r >> 4) & 1 ? -1 : 1;
  (*m)[1][c1] = (r >> 5) & 1 ? -1 : 1;
  (*m)[2][c2] = (r >> 6) & 1 ? -1 : 1;
  return true;
}

}  // namespace

const std::array<Rgba, 256>& default_vox_palette() {
  // Index 0 unused; 1..215: the 6x6x6 colour cube (components ff, cc, 99, 66, 33, 00; blue
  // fastest, red slowest) without black; 216..255: ramps of red, green, blue and grey
  // (ee dd bb aa 88 77 55 44 22 11).
  static const std::array<Rgba, 256> palette = [] {
    std::array<Rgba, 256> p{};
    int i = 1;
    for (int r = 0; r < 6; ++r)
      for (int g = 0; g < 6; ++g)
        for (int b = 0; b < 6; ++b) {
          if (i > 215) break;
          p[i++] = {static_cast<std::uint8_t>(0xff - 0x33 * r), static_cast<std::uint8_t>(0xff - 0x33 * g),
                    static_cast<std::uint8_t>(0xff - 0x33 * b), 0xff};
        }
    const std::uint8_t ramp[10] = {0xee, 0xdd, 0xbb, 0xaa, 0x88, 0x77, 0x55, 0x44, 0x22, 0x11};
    for (int channel = 0; channel < 4; ++channel)
      for (int k = 0; k < 10; ++k) {
        Rgba c{0, 0, 0, 0xff};
        if (channel == 3) c = {ramp[k], ramp[k], ramp[k], 0xff};
        else c[channel] = ramp[k];
        p[i++] = c;
      }
    return p;
  }();
  return palette;
}

StatusOr<VoxelModel> read_vox(const std::string& bytes, const ReadLimits& limits) {
  if (bytes.size() > limits.max_file_bytes) return Unsupported("vox: file larger than the limit");
  if (bytes.size() < 8 || bytes.compare(0, 4, "VOX ") != 0) return bad("not a MagicaVoxel file (no \"VOX \" magic)", 0);
  VoxelModel out;
  out.palette = default_vox_palette();
  out.has_colors = true;

  Cursor top(bytes, 4, bytes.size());
  std::int32_t version = 0;
  top.read_i32(&version);
  std::string id;
  std::int32_t content = 0, children = 0;
  if (!top.read_id(&id) || !top.read_i32(&content) || !top.read_i32(&children))
    return bad("truncated before the MAIN chunk", top.pos());
  if (id != "MAIN") return bad("first chunk is '" + printable(id) + "', expected MAIN", 8);
  if (content < 0 || children < 0 || static_cast<std::size_t>(content) > top.left() ||
      static_cast<std::size_t>(children) > top.left() - static_cast<std::size_t>(content))
    return bad("MAIN chunk sizes exceed the file", 12);

  std::vector<Model> models;
  std::map<int, Node> nodes;
  bool pending_size = false;
  std::set<std::string> skipped;
  const std::size_t main_end = top.pos() + static_cast<std::size_t>(content) + static_cast<std::size_t>(children);
  Cursor cur(bytes, top.pos() + static_cast<std::size_t>(content), main_end);
  while (cur.left() > 0) {
    const std::size_t at = cur.pos();
    if (!cur.read_id(&id) || !cur.read_i32(&content) || !cur.read_i32(&children))
      return bad("truncated chunk header", at);
    if (content < 0 || children < 0 || static_cast<std::size_t>(content) > cur.left() ||
        static_cast<std::size_t>(children) > cur.left() - static_cast<std::size_t>(content))
      return bad("chunk '" + printable(id) + "' sizes exceed the file", at);
    const std::size_t body = cur.pos();
    Cursor c(bytes, body, body + static_cast<std::size_t>(content));
    if (id == "SIZE") {
      Model m;
      for (int& s : m.size) {
        std::int32_t v = 0;
        if (!c.read_i32(&v)) return bad("truncated SIZE chunk", at);
        if (v < 1 || v > 2048) return bad("model size " + std::to_string(v) + " out of range [1, 2048]", at);
        s = v;
      }
      models.push_back(m);
      pending_size = true;
    } else if (id == "XYZI") {
      if (!pending_size) return bad("XYZI chunk without a SIZE chunk before it", at);
      pending_size = false;
      std::int32_t n = 0;
      if (!c.read_i32(&n) || n < 0 || static_cast<std::size_t>(n) > c.left() / 4)
        return bad("XYZI voxel count exceeds the chunk", at);
      Model& m = models.back();
      m.voxels.resize(static_cast<std::size_t>(n));
      for (auto& v : m.voxels)
        for (auto& b : v) c.read_u8(&b);
      for (const auto& v : m.voxels)
        if (v[0] >= m.size[0] || v[1] >= m.size[1] || v[2] >= m.size[2])
          return bad("voxel outside its model's SIZE", at);
    } else if (id == "RGBA") {
      if (c.left() < 4 * 256) return bad("truncated RGBA chunk", at);
      for (int i = 0; i < 255; ++i)
        for (auto& b : out.palette[i + 1]) c.read_u8(&b);
    } else if (id == "nTRN" || id == "nGRP" || id == "nSHP") {
      std::int32_t node_id = 0;
      std::map<std::string, std::string> attrs;
      if (!c.read_i32(&node_id) || !c.read_dict(&attrs)) return bad("truncated " + id + " chunk", at);
      Node node;
      if (id == "nTRN") {
        std::int32_t child = 0, reserved = 0, layer = 0, frames = 0;
        if (!c.read_i32(&child) || !c.read_i32(&reserved) || !c.read_i32(&layer) || !c.read_i32(&frames) ||
            frames < 0 || static_cast<std::size_t>(frames) > c.left() / 4)
          return bad("truncated nTRN chunk", at);
        node.kind = Node::kTransform;
        node.children = {child};
        for (std::int32_t f = 0; f < frames; ++f) {
          std::map<std::string, std::string> frame;
          if (!c.read_dict(&frame)) return bad("truncated nTRN frame", at);
          if (f != 0) continue;  // animation frames: the first one places the model
          if (auto it = frame.find("_t"); it != frame.end()) {
            std::istringstream in(it->second);
            for (int& t : node.frame.t) {
              long long v = 0;
              if (!(in >> v) || v < -100000 || v > 100000) return bad("nTRN translation '" + it->second + "'", at);
              t = static_cast<int>(v);
            }
          }
          if (auto it = frame.find("_r"); it != frame.end()) {
            std::istringstream in(it->second);
            int r = 0;
            if (!(in >> r) || !decode_rotation(r, &node.frame.rot)) return bad("nTRN rotation '" + it->second + "'", at);
          }
        }
      } else if (id == "nGRP") {
        std::int32_t n = 0;
        if (!c.read_i32(&n) || n < 0 || static_cast<std::size_t>(n) > c.left() / 4) return bad("truncated nGRP chunk", at);
        node.kind = Node::kGroup;
        for (std::int32_t k = 0; k < n; ++k) {
          std::int32_t child = 0;
          c.read_i32(&child);
          node.children.push_back(child);
        }
      } else {
        std::int32_t n = 0;
        if (!c.read_i32(&n) || n < 0 || static_cast<std::size_t>(n) > c.left() / 8) return bad("truncated nSHP chunk", at);
        node.kind = Node::kShape;
        for (std::int32_t k = 0; k < n; ++k) {
          std::int32_t model = 0;
          std::map<std::string, std::string> model_attrs;
          if (!c.read_i32(&model) || !c.read_dict(&model_attrs)) return bad("truncated nSHP chunk", at);
          node.children.push_back(model);
        }
      }
      if (!nodes.emplace(node_id, node).second) return bad("scene graph node " + std::to_string(node_id) + " defined twice", at);
    } else {
      skipped.insert(printable(id));  // PACK (the count is implied), MATL, MATT, LAYR, rOBJ, ...
    }
    // Children of non-MAIN chunks hold nothing we read: skip content and children alike.
    cur = Cursor(bytes, body + static_cast<std::size_t>(content) + static_cast<std::size_t>(children), main_end);
  }
  if (models.empty()) return bad("no model (SIZE / XYZI chunks)", bytes.size());
  if (pending_size) return bad("SIZE chunk without its XYZI chunk", bytes.size());

  // Placement: walk the scene graph from node 0, composing transforms; a model's voxel v goes to
  // R (v - floor(size / 2)) + t. Without a scene graph every model sits at the origin.
  struct Placed {
    int model;
    Transform xf;
  };
  std::vector<Placed> placed;
  if (nodes.count(0)) {
    int visits = 0;  // bounds the work on graphs that reuse nodes (or loop)
    std::function<Status(int, const Transform&, int)> walk = [&](int id_, const Transform& parent, int depth) -> Status {
      if (depth > 64) return bad("scene graph deeper than 64 (or cyclic)", 0);
      if (++visits > 100000) return bad("scene graph with more than 100000 node visits", 0);
      auto it = nodes.find(id_);
      if (it == nodes.end()) return bad("scene graph refers to missing node " + std::to_string(id_), 0);
      const Node& n = it->second;
      if (n.kind == Node::kShape) {
        for (int m : n.children) {
          if (m < 0 || m >= static_cast<int>(models.size())) return bad("nSHP refers to missing model " + std::to_string(m), 0);
          placed.push_back({m, parent});
        }
        return Status::Ok();
      }
      Transform xf = parent;
      if (n.kind == Node::kTransform) {
        // parent * local: rotation R_p R_l, translation R_p t_l + t_p.
        for (int r = 0; r < 3; ++r) {
          xf.t[r] = parent.t[r];
          for (int k = 0; k < 3; ++k) {
            xf.t[r] += parent.rot[r][k] * n.frame.t[k];
            xf.rot[r][k] = 0;
            for (int l = 0; l < 3; ++l) xf.rot[r][k] += parent.rot[r][l] * n.frame.rot[l][k];
          }
        }
      }
      for (int child : n.children)
        if (Status st = walk(child, xf, depth + 1); !st.ok()) return st;
      return Status::Ok();
    };
    if (Status st = walk(0, Transform{}, 0); !st.ok()) return st;
  } else {
    for (int m = 0; m < static_cast<int>(models.size()); ++m) placed.push_back({m, Transform{}});
  }
  if (placed.empty()) return bad("the scene graph places no model", 0);

  // Merged grid: the bounding box of every placed voxel.
  std::array<long long, 3> lo{LLONG_MAX, LLONG_MAX, LLONG_MAX}, hi{LLONG_MIN, LLONG_MIN, LLONG_MIN};
  auto place = [&](const Placed& p, const std::array<std::uint8_t, 4>& v) {
    const Model& m = models[p.model];
    std::array<long long, 3> w{};
    for (int r = 0; r < 3; ++r) {
      w[r] = p.xf.t[r];
      for (int k = 0; k < 3; ++k) w[r] += static_cast<long long>(p.xf.rot[r][k]) * (v[k] - m.size[k] / 2);
    }
    return w;
  };
  std::size_t total = 0;
  for (const Placed& p : placed)
    for (const auto& v : models[p.model].voxels) {
      const auto w = place(p, v);
      for (int r = 0; r < 3; ++r) {
        lo[r] = std::min(lo[r], w[r]);
        hi[r] = std::max(hi[r], w[r]);
      }
      ++total;
    }
  if (total == 0) return bad("every model is empty", 0);
  digital::VoxelVolume& vol = out.volume;
  std::size_t cells = 1;
  for (int r = 0; r < 3; ++r) {
    vol.size[r] = static_cast<int>(hi[r] - lo[r] + 1);
    cells *= static_cast<std::size_t>(vol.size[r]);
    if (cells > limits.max_voxels) return Unsupported("vox: merged grid larger than the voxel limit");
  }
  vol.values.assign(cells, 0);
  for (const Placed& p : placed)
    for (const auto& v : models[p.model].voxels) {
      const auto w = place(p, v);
      if (v[3] == 0) continue;  // index 0 is empty
      vol.values[vol.index(static_cast<int>(w[0] - lo[0]), static_cast<int>(w[1] - lo[1]), static_cast<int>(w[2] - lo[2]))] = v[3];
    }
  for (int r = 0; r < 3; ++r) vol.origin[r] = static_cast<double>(lo[r]);
  out.models = static_cast<int>(placed.size());
  (void)version;
  if (!skipped.empty()) {
    std::string list;
    for (const auto& s : skipped) list += (list.empty() ? "" : ", ") + s;
    out.notes.push_back("vox: skipped chunks " + list);
  }
  return out;
}

}  // namespace unfold::voxel
