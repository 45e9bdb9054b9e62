#include "gltf_test_util.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <algorithm>
#include <array>

namespace unfold::gltf::test {

namespace {
// The env var UNFOLD_NODE_MODULES overrides the configured folder.
const std::string kNodeModules =
    std::getenv("UNFOLD_NODE_MODULES") ? std::getenv("UNFOLD_NODE_MODULES") : UNFOLD_NODE_MODULES;
const std::string kScripts = UNFOLD_GLTF_TEST_DIR;

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

std::vector<fs::path> sample_files() {
  std::vector<fs::path> out;
  for (const std::string& rel : corpus::files("gltf", {".gltf", ".glb"}, /*recursive=*/true))
    out.push_back(corpus::path("gltf/" + rel));
  return out;
}

std::string sample_name(const fs::path& path) {
  std::string s = path.string();
  for (const fs::path& root : corpus::roots()) {
    const std::string prefix = (root / "gltf").string() + "/";
    if (s.rfind(prefix, 0) == 0) {
      s = s.substr(prefix.size());
      break;
    }
  }
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return s;
}

bool small_tests() {
  const char* v = std::getenv("UNFOLD_SMALL_TESTS");
  return v != nullptr && std::string(v) == "1";
}

std::string node_modules() { return kNodeModules; }

std::string node_tools_missing() {
  int rc = 0;
  run_capture("node --version", &rc);
  if (rc != 0) return "node is not installed";
  for (const char* m : {"gltf-validator/package.json", "@gltf-transform/core/package.json",
                        "@gltf-transform/extensions/package.json", "draco3dgltf/package.json",
                        ".bin/gltf-transform"}) {
    if (!fs::exists(fs::path(kNodeModules) / m)) return kNodeModules + "/" + m + " is missing";
  }
  return "";
}

std::string run_capture(const std::string& command, int* rc) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) {
    *rc = -1;
    return out;
  }
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

Json validate(const fs::path& file) {
  int rc = 0;
  const std::string out = run_capture("node " + quote(kScripts + "/validate.js") + " " +
                                          quote(kNodeModules + "/gltf-validator") + " " +
                                          quote(fs::absolute(file).string()) + " 2>&1",
                                      &rc);
  Json j = Json::parse(out, nullptr, false);
  if (j.is_discarded()) return Json{{"errors", -1}, {"output", out}};
  return j;
}

Json decode_with_gltf_transform(const fs::path& file) {
  int rc = 0;
  const std::string out = run_capture("node " + quote(kScripts + "/decode.js") + " " +
                                          quote(kNodeModules) + " " +
                                          quote(fs::absolute(file).string()),
                                      &rc);
  if (rc != 0) return nullptr;
  Json j = Json::parse(out, nullptr, false);
  return j.is_discarded() ? Json(nullptr) : j;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::path(UNFOLD_BIN_DIR) / ".." / "gltf_test_tmp" / name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir;
}

namespace {

// Appends a value's bytes to the buffer.
template <class T>
void put(std::string* bin, T v) {
  bin->append(reinterpret_cast<const char*>(&v), sizeof v);
}
void align(std::string* bin) {
  while (bin->size() % 4) bin->push_back('\0');
}

}  // namespace

std::string make_disc_glb(const DiscOptions& o) {
  const int n = o.n;
  // Grid over [0,1]^2 lifted onto a bump; the left half (x <= mid) is primitive 0, the right
  // half primitive 1, each with its own copy of the middle column.
  const int mid = n / 2;
  auto pos = [&](int i, int j) {
    const double x = double(i) / (n - 1), y = double(j) / (n - 1);
    return std::array<float, 3>{float(x), float(y),
                                float(0.25 * std::sin(3 * x) * std::cos(2 * y))};
  };
  Json accessors = Json::array(), views = Json::array(), prims = Json::array();
  std::string bin;
  auto add_view = [&](std::size_t start, int stride, int target) {
    Json v = {{"buffer", 0}, {"byteOffset", start}, {"byteLength", bin.size() - start}};
    if (stride) v["byteStride"] = stride;
    if (target) v["target"] = target;
    views.push_back(v);
    return int(views.size()) - 1;
  };
  for (int part = 0; part < 2; ++part) {
    const int i0 = part == 0 ? 0 : mid, i1 = part == 0 ? mid : n - 1;
    const int w = i1 - i0 + 1;
    std::vector<std::array<int, 2>> verts;
    for (int j = 0; j < n; ++j) {
      for (int i = i0; i <= i1; ++i) verts.push_back({i, j});
    }
    std::vector<uint32_t> tris;
    for (int j = 0; j + 1 < n; ++j) {
      for (int i = 0; i + 1 < w; ++i) {
        const uint32_t a = j * w + i, b = a + 1, c = a + w, d = c + 1;
        tris.insert(tris.end(), {a, b, d, a, d, c});
      }
    }
    // Primitive 1 is not indexed: expand the vertices per corner.
    if (part == 1) {
      std::vector<std::array<int, 2>> expanded;
      for (uint32_t t : tris) expanded.push_back(verts[t]);
      verts = expanded;
      tris.clear();
    }
    const int count = int(verts.size());
    Json attrs;
    // POSITION
    std::size_t start = bin.size();
    float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
    for (int k = 0; k < count; ++k) {
      auto p = pos(verts[k][0], verts[k][1]);
      if (o.nan_position && part == 0 && k == 3) p[2] = std::nanf("");
      for (int c = 0; c < 3; ++c) {
        put(&bin, p[c]);
        if (std::isfinite(p[c])) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
      }
    }
    accessors.push_back({{"bufferView", add_view(start, 0, 34962)}, {"componentType", 5126},
                         {"count", count}, {"type", "VEC3"}, {"min", {lo[0], lo[1], lo[2]}},
                         {"max", {hi[0], hi[1], hi[2]}}});
    attrs["POSITION"] = accessors.size() - 1;
    // NORMAL (approximate; only carried)
    start = bin.size();
    for (int k = 0; k < count; ++k) {
      const double x = double(verts[k][0]) / (n - 1), y = double(verts[k][1]) / (n - 1);
      double nx = -0.75 * std::cos(3 * x) * std::cos(2 * y), ny = 0.5 * std::sin(3 * x) * std::sin(2 * y), nz = 1;
      const double l = std::sqrt(nx * nx + ny * ny + nz * nz);
      put(&bin, float(nx / l));
      put(&bin, float(ny / l));
      put(&bin, float(nz / l));
    }
    accessors.push_back({{"bufferView", add_view(start, 0, 34962)}, {"componentType", 5126},
                         {"count", count}, {"type", "VEC3"}});
    attrs["NORMAL"] = accessors.size() - 1;
    // TEXCOORD_0: a planar projection
    start = bin.size();
    for (int k = 0; k < count; ++k) {
      put(&bin, float(verts[k][0]) / (n - 1));
      put(&bin, 1.0f - float(verts[k][1]) / (n - 1));
    }
    accessors.push_back({{"bufferView", add_view(start, 0, 34962)}, {"componentType", 5126},
                         {"count", count}, {"type", "VEC2"}});
    attrs["TEXCOORD_0"] = accessors.size() - 1;
    // TEXCOORD_1: normalized unsigned short
    start = bin.size();
    for (int k = 0; k < count; ++k) {
      put(&bin, uint16_t(verts[k][0] * 1000));
      put(&bin, uint16_t(verts[k][1] * 1000));
    }
    accessors.push_back({{"bufferView", add_view(start, 0, 34962)}, {"componentType", 5123},
                         {"normalized", true}, {"count", count}, {"type", "VEC2"}});
    attrs["TEXCOORD_1"] = accessors.size() - 1;
    // COLOR_0: normalized ubyte VEC3 with a 4-byte stride
    align(&bin);
    start = bin.size();
    for (int k = 0; k < count; ++k) {
      put(&bin, uint8_t(verts[k][0] * 20));
      put(&bin, uint8_t(verts[k][1] * 20));
      put(&bin, uint8_t(part * 200));
      put(&bin, uint8_t(0));
    }
    accessors.push_back({{"bufferView", add_view(start, 4, 34962)}, {"componentType", 5121},
                         {"normalized", true}, {"count", count}, {"type", "VEC3"}});
    attrs["COLOR_0"] = accessors.size() - 1;
    if (o.skinned) {
      // JOINTS_0: joints 0 and 1 (ubyte VEC4); WEIGHTS_0: 1 - x and x (float VEC4).
      start = bin.size();
      for (int k = 0; k < count; ++k) {
        const uint8_t second = verts[k][0] == 0 ? 0 : 1;  // weight 0 there: joint 0 (validator)
        for (uint8_t j : {uint8_t(0), second, uint8_t(0), uint8_t(0)}) put(&bin, j);
      }
      accessors.push_back({{"bufferView", add_view(start, 0, 34962)}, {"componentType", 5121},
                           {"count", count}, {"type", "VEC4"}});
      attrs["JOINTS_0"] = accessors.size() - 1;
      start = bin.size();
      for (int k = 0; k < count; ++k) {
        const float x = float(verts[k][0]) / (n - 1);
        for (float weight : {1 - x, x, 0.f, 0.f}) put(&bin, weight);
      }
      accessors.push_back({{"bufferView", add_view(start, 0, 34962)}, {"componentType", 5126},
                           {"count", count}, {"type", "VEC4"}});
      attrs["WEIGHTS_0"] = accessors.size() - 1;
    }
    Json prim = {{"attributes", attrs}, {"material", 0}};
    if (!tris.empty()) {
      if (o.index_past_end >= 0 && part == 0) tris[o.index_past_end] = count + 5;
      start = bin.size();
      for (uint32_t t : tris) put(&bin, uint16_t(t));
      align(&bin);
      accessors.push_back({{"bufferView", add_view(start, 0, 34963)}, {"componentType", 5123},
                           {"count", tris.size()}, {"type", "SCALAR"}});
      prim["indices"] = accessors.size() - 1;
    }
    if (o.morph_target) {
      // Sparse-only accessor: two displaced vertices.
      start = bin.size();
      put(&bin, uint16_t(1));
      put(&bin, uint16_t(2));
      const int iv = add_view(start, 0, 0);
      start = bin.size();
      for (float v : {0.f, 0.f, 0.1f, 0.f, 0.f, 0.2f}) put(&bin, v);
      const int vv = add_view(start, 0, 0);
      accessors.push_back({{"componentType", 5126}, {"count", count}, {"type", "VEC3"},
                           {"min", {0, 0, 0}}, {"max", {0, 0, 0.2}},
                           {"sparse", {{"count", 2},
                                       {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                       {"values", {{"bufferView", vv}}}}}});
      prim["targets"] = Json::array({{{"POSITION", accessors.size() - 1}}});
    }
    prims.push_back(prim);
  }
  align(&bin);
  Json mesh = {{"name", "disc"}, {"primitives", prims}};
  if (o.morph_target) mesh["weights"] = {0.5};
  Json nodes = {{{"mesh", 0}, {"name", "a"}}, {{"mesh", 0}, {"name", "b"}, {"translation", {2, 0, 0}}}};
  Json skins = Json::array();
  if (o.skinned) {
    // Joint 0 at the origin, joint 1 (its child) at x = 1; inverse bind matrices (column-major).
    const std::size_t start = bin.size();
    for (float tx : {0.f, -1.f})
      for (float v : {1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, tx, 0.f, 0.f, 1.f}) put(&bin, v);
    accessors.push_back({{"bufferView", add_view(start, 0, 0)}, {"componentType", 5126}, {"count", 2}, {"type", "MAT4"}});
    nodes = {{{"mesh", 0}, {"name", "a"}, {"skin", 0}},
             {{"name", "root joint"}, {"children", {2}}},
             {{"name", "tip joint"}, {"translation", {1, 0, 0}}}};
    skins.push_back({{"joints", {1, 2}}, {"skeleton", 1}, {"inverseBindMatrices", accessors.size() - 1}});
  }
  const std::string png =
      "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg==";
  Json doc = {
      {"asset", {{"version", "2.0"}, {"generator", "unfold gltf_test"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0, 1}}}}},
      {"nodes", nodes},
      {"meshes", {mesh}},
      {"materials", {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}}},
      {"textures", {{{"source", 0}, {"sampler", 0}}}},
      {"samplers", {Json::object()}},
      {"images", {{{"uri", png}}}},
      {"accessors", accessors},
      {"bufferViews", views},
      {"buffers", {{{"byteLength", bin.size()}}}},
  };
  if (!skins.empty()) doc["skins"] = skins;
  std::string json = doc.dump();
  while (json.size() % 4) json += ' ';
  std::string out;
  put(&out, uint32_t(0x46546C67));
  put(&out, uint32_t(2));
  put(&out, uint32_t(12 + 8 + json.size() + 8 + bin.size()));
  put(&out, uint32_t(json.size()));
  put(&out, uint32_t(0x4E4F534A));
  out += json;
  put(&out, uint32_t(bin.size()));
  put(&out, uint32_t(0x004E4942));
  out += bin;
  return out;
}

std::vector<uint32_t> triangle_corners(const tinygltf::Model& model, const tinygltf::Primitive& p) {
  AccessorData positions;
  if (!read_accessor(model, p.attributes.at("POSITION"), "test", &positions).ok()) return {};
  std::vector<uint32_t> order;
  if (p.indices >= 0) {
    AccessorData idx;
    if (!read_accessor(model, p.indices, "test", &idx).ok()) return {};
    for (int i = 0; i < idx.count; ++i) order.push_back(idx.get_uint(i, 0));
  } else {
    for (int i = 0; i < positions.count; ++i) order.push_back(uint32_t(i));
  }
  std::vector<uint32_t> out;
  auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (a != b && b != c && a != c) out.insert(out.end(), {a, b, c});
  };
  const int mode = p.mode < 0 ? 4 : p.mode;
  if (mode == 4) {
    for (std::size_t i = 0; i + 2 < order.size(); i += 3) tri(order[i], order[i + 1], order[i + 2]);
  } else if (mode == 5) {
    for (std::size_t i = 0; i + 2 < order.size(); ++i) {
      if (i % 2) {
        tri(order[i + 1], order[i], order[i + 2]);
      } else {
        tri(order[i], order[i + 1], order[i + 2]);
      }
    }
  } else if (mode == 6) {
    for (std::size_t i = 1; i + 1 < order.size(); ++i) tri(order[0], order[i], order[i + 1]);
  }
  return out;
}

std::string element(const AccessorData& data, uint32_t i) {
  const std::size_t e = data.element_size();
  return std::string(reinterpret_cast<const char*>(data.bytes.data()) + i * e, e);
}

}  // namespace unfold::gltf::test
