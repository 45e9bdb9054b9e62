// Closed voxel objects through the atlas path: `unfold model.vox -o model.glb` for every .vox in
// ../shared/meshes/voxel, as a child process. Each GLB is checked on its own bytes, independently
// of the writer: the Khronos validator; the UV triangles (TEXCOORD_0) all in [0,1], none flipped
// (zero-area ones at most 1 in 10,000) and none overlapping another (rasterised here at the texture's resolution, which is the
// packing resolution); and the texture (PNG inflated here with zlib, any PNG filter) shows, at
// the UV centre of every surfel, the palette colour of the voxel behind that surfel (found from
// the surfel's own position and orientation in the GLB, in the volume read from the .vox).
//
// With UNFOLD_SMALL_TESTS=1 (sanitizer CI), models with more than kSmallTestMaxSurfels surfels
// are skipped.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "../corpus.h"
#include "gltf_test_util.h"
#include "unfold/digital.h"
#include "unfold/voxel/voxel_io.h"

namespace unfold::voxel {
namespace {

namespace fs = std::filesystem;
using gltf::test::Json;

constexpr std::size_t kSmallTestMaxSurfels = 3000;

std::vector<std::string> vox_models() {
  std::vector<std::string> names;
  for (const std::string& file : corpus::files("voxel", {".vox"}))
    names.push_back(fs::path(file).stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::uint32_t u32_le(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}
std::uint32_t u32_be(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<std::uint8_t>(s[at + k]);
  return v;
}

struct Glb {
  Json doc;
  std::string bin;
  std::string view(int index) const {
    const Json& v = doc["bufferViews"][index];
    return bin.substr(v["byteOffset"].get<std::size_t>(), v["byteLength"].get<std::size_t>());
  }
  // A tightly packed accessor's components as doubles.
  template <typename T>
  std::vector<T> accessor(int index, int components) const {
    const Json& a = doc["accessors"][index];
    const std::string bytes = view(a["bufferView"].get<int>());
    std::vector<T> out(a["count"].get<std::size_t>() * components);
    EXPECT_GE(bytes.size(), out.size() * sizeof(T));
    std::memcpy(out.data(), bytes.data(), std::min(bytes.size(), out.size() * sizeof(T)));
    return out;
  }
};

Glb parse_glb(const std::string& bytes) {
  Glb g;
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0) return g;
  const std::uint32_t jlen = u32_le(bytes, 12);
  g.doc = Json::parse(bytes.substr(20, jlen), nullptr, false);
  if (20 + jlen + 8 <= bytes.size()) g.bin = bytes.substr(20 + jlen + 8, u32_le(bytes, 20 + jlen));
  return g;
}

struct Rgba8Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
};

// An 8-bit RGBA, non-interlaced PNG: IDAT inflated with zlib, every PNG filter (0-4) undone.
bool decode_rgba_png(const std::string& png, Rgba8Image* img, std::string* why) {
  if (png.size() < 8 || png.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0) return *why = "signature", false;
  std::string idat;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::uint32_t len = u32_be(png, at);
    if (len > png.size() - at - 12) return *why = "truncated chunk", false;
    const std::string type = png.substr(at + 4, 4);
    if (type == "IHDR") {
      img->width = static_cast<int>(u32_be(png, at + 8));
      img->height = static_cast<int>(u32_be(png, at + 12));
      if (png[at + 16] != 8 || png[at + 17] != 6 || png[at + 20] != 0) return *why = "not 8-bit RGBA", false;
    } else if (type == "IDAT") {
      idat += png.substr(at + 8, len);
    }
    at += 12 + len;
  }
  if (img->width <= 0 || img->height <= 0) return *why = "no IHDR", false;
  const std::size_t stride = 4 * static_cast<std::size_t>(img->width);
  std::vector<std::uint8_t> raw((stride + 1) * img->height);
  uLongf len = static_cast<uLongf>(raw.size());
  if (uncompress(raw.data(), &len, reinterpret_cast<const Bytef*>(idat.data()), static_cast<uLong>(idat.size())) != Z_OK ||
      len != raw.size())
    return *why = "inflate", false;
  img->rgba.assign(stride * img->height, 0);
  for (int y = 0; y < img->height; ++y) {
    const std::uint8_t filter = raw[y * (stride + 1)];
    const std::uint8_t* in = &raw[y * (stride + 1) + 1];
    std::uint8_t* out = &img->rgba[y * stride];
    const std::uint8_t* up = y > 0 ? &img->rgba[(y - 1) * stride] : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= 4 ? out[i - 4] : 0, b = up ? up[i] : 0, c = (up && i >= 4) ? up[i - 4] : 0;
      int pred = 0;
      switch (filter) {
        case 0: pred = 0; break;
        case 1: pred = a; break;
        case 2: pred = b; break;
        case 3: pred = (a + b) / 2; break;
        case 4: {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
          break;
        }
        default: return *why = "bad filter", false;
      }
      out[i] = static_cast<std::uint8_t>(in[i] + pred);
    }
  }
  return true;
}

class VoxAtlas : public ::testing::TestWithParam<std::string> {};

TEST_P(VoxAtlas, TexturedGlbWithoutFoldsShowsTheVoxelColours) {
  const std::string name = GetParam();
  const fs::path input = corpus::path("voxel/" + name + ".vox");
  StatusOr<VoxelModel> model = read_voxel_file(input.string());
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  StatusOr<digital::SurfelMesh> surfels = digital::extract_surfels(model->volume);
  ASSERT_TRUE(surfels.ok()) << surfels.status().ToString();
  const std::size_t num_surfels = surfels->mesh.num_faces();
  if (gltf::test::small_tests() && num_surfels > kSmallTestMaxSurfels)
    GTEST_SKIP() << name << ": " << num_surfels << " surfels > " << kSmallTestMaxSurfels << " (UNFOLD_SMALL_TESTS=1)";

  const fs::path dir = gltf::test::temp_dir("voxel_atlas_" + name);
  const fs::path out = dir / (name + ".glb");
  int rc = 0;
  const std::string log = gltf::test::run_capture(std::string(UNFOLD_BIN_DIR) + "/unfold " + input.string() + " -o " +
                                                      out.string() + " --stats " + (dir / "stats.json").string() + " 2>&1",
                                                  &rc);
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << log;

  // Stats: the atlas keys, the digital structure with the whole object's normals.
  const Json stats = Json::parse(gltf::test::read_file(dir / "stats.json"), nullptr, false);
  ASSERT_TRUE(stats.is_object());
  for (const char* key : {"charts", "packing_efficiency", "seam_length_ratio", "chart_stats", "repairs"})
    EXPECT_TRUE(stats.contains(key)) << key;
  EXPECT_GE(stats["charts"].get<int>(), 1);
  EXPECT_GT(stats["packing_efficiency"].get<double>(), 0.0);
  EXPECT_LE(stats["packing_efficiency"].get<double>(), 1.0);
  EXPECT_EQ(stats["structure"], "digital");
  EXPECT_EQ(stats["flipped_faces"], 0);
  EXPECT_EQ(stats["overlapping_faces"], 0);
  EXPECT_NE(stats.dump().find("normals of the whole object"), std::string::npos) << stats["notes"].dump();

  const Glb glb = parse_glb(gltf::test::read_file(out));
  ASSERT_TRUE(glb.doc.is_object());
  const Json& prim = glb.doc["meshes"][0]["primitives"][0];
  const std::vector<float> pos = glb.accessor<float>(prim["attributes"]["POSITION"].get<int>(), 3);
  const std::vector<float> tex = glb.accessor<float>(prim["attributes"]["TEXCOORD_0"].get<int>(), 2);
  const std::vector<std::uint32_t> idx = glb.accessor<std::uint32_t>(prim["indices"].get<int>(), 1);
  const std::size_t nv = pos.size() / 3;
  ASSERT_EQ(tex.size(), 2 * nv);
  ASSERT_EQ(idx.size(), 6 * num_surfels);  // two triangles per surfel, none dropped
  EXPECT_GT(nv, surfels->mesh.num_vertices());  // split at the seams
  for (std::uint32_t i : idx) ASSERT_LT(i, nv);
  for (float t : tex) {
    EXPECT_GE(t, 0.0f);
    EXPECT_LE(t, 1.0f);
  }

  // The texture.
  ASSERT_EQ(glb.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
  const int image = glb.doc["textures"][0]["source"].get<int>();
  Rgba8Image img;
  std::string png_error;
  ASSERT_TRUE(decode_rgba_png(glb.view(glb.doc["images"][image]["bufferView"].get<int>()), &img, &png_error))
      << png_error;
  ASSERT_EQ(img.width, img.height);
  const int res = img.width;

  // Flips and overlaps: signed areas in (s, 1 - t) (glTF's t runs down the image), and every
  // texel centre strictly inside at most one triangle.
  auto uv_of = [&](std::uint32_t v) { return std::array<double, 2>{tex[2 * v], 1.0 - tex[2 * v + 1]}; };
  int flipped = 0, degenerate = 0;
  std::vector<std::uint16_t> cover(static_cast<std::size_t>(res) * res, 0);
  for (std::size_t t = 0; t < idx.size(); t += 3) {
    std::array<std::array<double, 2>, 3> p;
    for (int k = 0; k < 3; ++k) {
      p[k] = uv_of(idx[t + k]);
      p[k] = {p[k][0] * res, p[k][1] * res};
    }
    const double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
    if (!(area >= 0)) {
      ++flipped;
      continue;
    }
    if (area == 0) {
      ++degenerate;
      continue;
    }
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0][0], p[1][0], p[2][0]}))));
    const int x1 = std::min(res - 1, static_cast<int>(std::ceil(std::max({p[0][0], p[1][0], p[2][0]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0][1], p[1][1], p[2][1]}))));
    const int y1 = std::min(res - 1, static_cast<int>(std::ceil(std::max({p[0][1], p[1][1], p[2][1]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        bool inside = true;
        for (int e = 0; e < 3 && inside; ++e) {
          const auto& a = p[e];
          const auto& b = p[(e + 1) % 3];
          const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
          inside = (b[0] - a[0]) * (y + 0.5 - a[1]) - (b[1] - a[1]) * (x + 0.5 - a[0]) > 1e-6 * len;
        }
        if (inside) ++cover[static_cast<std::size_t>(y) * res + x];
      }
  }
  EXPECT_EQ(flipped, 0);
  // Zero area in the GLB's float32 texcoords: a UV edge shorter than float rounding (teapot: one
  // triangle, an edge of ~1e-4 texel in the double layout of a chart the injectivity safeguard
  // laid out). Not a fold, but not a usable triangle either: at most one per 10,000.
  EXPECT_LE(degenerate * 10000, static_cast<int>(idx.size() / 3)) << degenerate << " zero-area UV triangles";
  if (degenerate > 0) std::printf("%s: %d zero-area UV triangles (float32)\n", name.c_str(), degenerate);
  const auto overlapping = std::count_if(cover.begin(), cover.end(), [](std::uint16_t c) { return c > 1; });
  EXPECT_EQ(overlapping, 0) << "texels covered by more than one UV triangle at " << res << "^2";

  // Colours: every surfel (two consecutive triangles (a, b, c), (a, c, d)); its voxel is the one
  // behind its centre along its outward normal, in grid units (the GLB is y-up: (x, z, -y)).
  const digital::VoxelVolume& vol = model->volume;
  auto grid_of = [&](std::uint32_t v) {
    const Vec3d p{pos[3 * v], -static_cast<double>(pos[3 * v + 2]), pos[3 * v + 1]};
    return Vec3d{(p[0] - vol.origin[0]) / vol.voxel_size, (p[1] - vol.origin[1]) / vol.voxel_size,
                 (p[2] - vol.origin[2]) / vol.voxel_size};
  };
  int wrong = 0, not_boundary = 0, reoriented = 0;
  for (std::size_t q = 0; q < num_surfels; ++q) {
    const std::uint32_t* t = &idx[6 * q];
    ASSERT_TRUE(t[3] == t[0] && t[4] == t[2]) << "surfel " << q << " is not two triangles of one quad";
    const std::uint32_t corners[4] = {t[0], t[1], t[2], t[5]};
    Vec3d centre{0, 0, 0};
    double s = 0, tt = 0;
    for (std::uint32_t v : corners) {
      const Vec3d g = grid_of(v);
      for (int a = 0; a < 3; ++a) centre[a] += 0.25 * g[a];
      s += 0.25 * tex[2 * v];
      tt += 0.25 * tex[2 * v + 1];
    }
    const Vec3d a = grid_of(t[0]), b = grid_of(t[1]), c = grid_of(t[2]);
    const Vec3d u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec3d n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(n[k]) > std::abs(n[axis])) axis = k;
    std::array<int, 3> inner, outer;
    for (int k = 0; k < 3; ++k) {
      const double off = k == axis ? (n[k] > 0 ? 0.5 : -0.5) : 0.0;
      inner[k] = static_cast<int>(std::floor(centre[k] - off + 1e-3));
      outer[k] = static_cast<int>(std::floor(centre[k] + off + 1e-3));
    }
    std::uint8_t value = vol.at(inner[0], inner[1], inner[2]);
    const std::uint8_t front = vol.at(outer[0], outer[1], outer[2]);
    if (value == 0 && front != 0) {
      // Facing into the object: a face the atlas's repair reoriented (it turns every closed
      // component outward by its signed volume, the surface of a cavity included); counted
      // against the stats below.
      ++reoriented;
      value = front;
    } else if (value == 0 || front != 0) {
      ++not_boundary;
      continue;
    }
    const Rgba& want = model->palette[value];
    const int x = std::min(res - 1, static_cast<int>(std::floor(s * res)));
    const int y = std::min(res - 1, static_cast<int>(std::floor(tt * res)));
    const std::uint8_t* got = &img.rgba[4 * (static_cast<std::size_t>(y) * res + x)];
    if (std::memcmp(got, want.data(), 3) != 0 || got[3] == 0) ++wrong;
  }
  EXPECT_EQ(not_boundary, 0) << "surfels without exactly one filled voxel beside them";
  int reported = 0;  // "reoriented N faces" in the repairs
  for (const auto& line : stats["repairs"]) {
    const std::string text = line.get<std::string>();
    if (text.rfind("reoriented ", 0) == 0) reported += std::atoi(text.c_str() + 11);
  }
  EXPECT_EQ(reoriented, reported) << stats["repairs"].dump();
  EXPECT_EQ(wrong, 0) << "of " << num_surfels << " surfels show another colour at their UV centre";
  std::printf("%s: %zu surfels, %d charts, packing efficiency %.3f, texture %d^2, GLB %zu vertices\n",
              name.c_str(), num_surfels, stats["charts"].get<int>(), stats["packing_efficiency"].get<double>(), res,
              nv);

  UNFOLD_REQUIRE_NODE_TOOLS();
  const Json report = gltf::test::validate(out);
  EXPECT_EQ(report["errors"], 0) << report.dump();
}

INSTANTIATE_TEST_SUITE_P(Models, VoxAtlas, ::testing::ValuesIn(vox_models()),
                         [](const ::testing::TestParamInfo<std::string>& param) { return param.param; });

}  // namespace
}  // namespace unfold::voxel
