// "bake": true (issue 20): textures re-sampled from the old UVs onto the new layout.
//  - the colour check: at 10,000 random surface points (fixed seed) of Duck, BoxTextured and
//    CesiumMilkTruck, the base colour looked up through the new UVs in the new texture equals
//    the one looked up through the old UVs in the old texture, to a mean difference below 2/255
//    per channel, away (2 texels) from the chart boundaries of both layouts; the written GLB
//    and .gltf are Khronos-validator clean;
//  - the wrap modes of the old sampler (repeat, mirrored repeat, clamp) over an old UV range > 1;
//  - errors: bake without overwrite, a corrupt image, an image whose header is over the limits,
//    a KHR_texture_transform, a bake over the byte budget; the image decoder on bad bytes.
#include <gtest/gtest.h>
#include <jpeglib.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <set>

#include "gltf_test_util.h"
#include "unfold/uvimage/image_decode.h"
#include "unfold/uvimage/png.h"
#include "unfold/uvimage/texture_bake.h"

namespace unfold::gltf::test {
namespace {

using uvimage::Image;
using uvimage::Wrap;

fs::path sample(const std::string& rel) { return corpus::path("gltf/" + rel); }

// The encoded bytes of image i of an asset (buffer view or data URI / external file).
std::string image_bytes(const Asset& asset, int i) {
  const tinygltf::Model& model = asset.impl().model;
  const tinygltf::Image& image = model.images.at(i);
  const ImageSource& src = asset.impl().images.at(i);
  if (src.origin != ImageOrigin::kBufferView)
    return std::string(src.bytes.begin(), src.bytes.end());
  const tinygltf::BufferView& v = model.bufferViews.at(image.bufferView);
  const auto& data = model.buffers.at(v.buffer).data;
  return std::string(data.begin() + v.byteOffset, data.begin() + v.byteOffset + v.byteLength);
}

struct Tex {
  Image image;
  Wrap s = Wrap::kRepeat, t = Wrap::kRepeat;
};
Tex texture_of(const Asset& asset, int texture) {
  const tinygltf::Model& model = asset.impl().model;
  const tinygltf::Texture& tx = model.textures.at(texture);
  Tex out;
  StatusOr<Image> img = uvimage::decode_image(image_bytes(asset, tx.source));
  EXPECT_TRUE(img.ok()) << img.status().ToString();
  if (img.ok()) out.image = std::move(img).value();
  if (tx.sampler >= 0) {
    out.s = uvimage::wrap_from_gl(model.samplers[tx.sampler].wrapS);
    out.t = uvimage::wrap_from_gl(model.samplers[tx.sampler].wrapT);
  }
  return out;
}

// Texels within `radius` texels of a chart boundary (a UV edge used by one triangle only, edges
// compared by their UV coordinates), on a w x h grid; wrapped (repeat) so old layouts outside
// [0,1] mark the texels they read.
struct SeamMask {
  int w = 0, h = 0;
  std::vector<char> near;
  bool at(double u, double v) const {
    long long x = static_cast<long long>(std::floor(u * w)),
              y = static_cast<long long>(std::floor(v * h));
    x = ((x % w) + w) % w;
    y = ((y % h) + h) % h;
    return near[std::size_t(y) * w + std::size_t(x)] != 0;
  }
};
using UV = std::array<double, 2>;
SeamMask seam_mask(const std::vector<UV>& corners, int w, int h, double radius) {
  SeamMask m;
  m.w = w;
  m.h = h;
  m.near.assign(std::size_t(w) * h, 0);
  std::map<std::pair<UV, UV>, int> uses;
  for (std::size_t t = 0; t + 2 < corners.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      UV a = corners[t + k], b = corners[t + (k + 1) % 3];
      if (b < a) std::swap(a, b);
      ++uses[{a, b}];
    }
  }
  for (const auto& [e, n] : uses) {
    if (n == 2) continue;
    const double ax = e.first[0] * w, ay = e.first[1] * h, bx = e.second[0] * w,
                 by = e.second[1] * h;
    const long long x0 = std::llround(std::floor(std::min(ax, bx) - radius - 1));
    const long long x1 = std::llround(std::ceil(std::max(ax, bx) + radius + 1));
    const long long y0 = std::llround(std::floor(std::min(ay, by) - radius - 1));
    const long long y1 = std::llround(std::ceil(std::max(ay, by) + radius + 1));
    if ((x1 - x0) * (y1 - y0) > 64LL * w * h) continue;
    for (long long y = y0; y <= y1; ++y) {
      for (long long x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5, ex = bx - ax, ey = by - ay;
        const double l2 = ex * ex + ey * ey;
        const double s =
            l2 > 0 ? std::clamp(((px - ax) * ex + (py - ay) * ey) / l2, 0.0, 1.0) : 0.0;
        const double dx = ax + s * ex - px, dy = ay + s * ey - py;
        if (dx * dx + dy * dy > radius * radius) continue;
        const long long wx = ((x % w) + w) % w, wy = ((y % h) + h) % h;
        m.near[std::size_t(wy) * w + std::size_t(wx)] = 1;
      }
    }
  }
  return m;
}

struct ColourCheck {
  int points = 0, compared = 0;
  std::array<double, 4> mean = {0, 0, 0, 0};
  double max = 0;
  int baked_primitives = 0;
};

// Colour check of `out` (unwrapped with overwrite + bake and read back from its file) against
// `in` (the input as read): per baked primitive, the base colour through old UV + old texture vs
// new UV + new texture.
ColourCheck colour_check(const Asset& in, const Asset& out, const Json& stats, int n_points) {
  const tinygltf::Model& im = in.impl().model;
  const tinygltf::Model& om = out.impl().model;
  struct Prim {
    std::vector<UV> old_uv, new_uv;  // 3 per triangle
    std::vector<double> area;        // 3D, per triangle
    int old_tex = -1, new_tex = -1;
  };
  std::vector<Prim> prims;
  for (const Json& mj : stats["meshes"]) {
    for (const Json& pj : mj["primitives"]) {
      if (pj.value("status", "") != "parameterized" || !pj.contains("old_texcoord_0_moved_to"))
        continue;
      const int m = mj["mesh"], p = pj["primitive"], slot = pj["old_texcoord_0_moved_to"];
      const tinygltf::Primitive& ip = im.meshes[m].primitives[p];
      const tinygltf::Primitive& op = om.meshes[m].primitives[p];
      if (ip.material < 0) continue;
      const auto& ibc = im.materials[ip.material].pbrMetallicRoughness.baseColorTexture;
      if (ibc.index < 0 || ibc.texCoord != 0) continue;
      const auto& obc = om.materials.at(op.material).pbrMetallicRoughness.baseColorTexture;
      EXPECT_GE(obc.index, 0) << "mesh " << m << " primitive " << p
                              << ": lost its base colour texture";
      EXPECT_EQ(obc.texCoord, 0) << "mesh " << m << " primitive " << p;
      if (obc.index < 0) continue;
      Prim pr;
      pr.old_tex = ibc.index;
      pr.new_tex = obc.index;
      AccessorData pos, nu, ol;
      EXPECT_TRUE(read_accessor(om, op.attributes.at("POSITION"), "POSITION", &pos).ok());
      EXPECT_TRUE(read_accessor(om, op.attributes.at("TEXCOORD_0"), "new", &nu).ok());
      EXPECT_TRUE(
          read_accessor(om, op.attributes.at("TEXCOORD_" + std::to_string(slot)), "old", &ol).ok());
      for (uint32_t v : triangle_corners(om, op)) {
        pr.new_uv.push_back({nu.get(v, 0), nu.get(v, 1)});
        pr.old_uv.push_back({ol.get(v, 0), ol.get(v, 1)});
      }
      const std::vector<uint32_t> c = triangle_corners(om, op);
      for (std::size_t t = 0; t + 2 < c.size(); t += 3) {
        double e1[3], e2[3];
        for (int k = 0; k < 3; ++k) {
          e1[k] = pos.get(c[t + 1], k) - pos.get(c[t], k);
          e2[k] = pos.get(c[t + 2], k) - pos.get(c[t], k);
        }
        const double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
                     cz = e1[0] * e2[1] - e1[1] * e2[0];
        pr.area.push_back(0.5 * std::sqrt(cx * cx + cy * cy + cz * cz));
      }
      prims.push_back(std::move(pr));
    }
  }
  ColourCheck cc;
  cc.baked_primitives = static_cast<int>(prims.size());
  if (prims.empty()) return cc;
  // Textures and masks, once per (texture) and per layout.
  std::map<int, Tex> old_tex, new_tex;
  std::map<int, std::vector<UV>> old_corners, new_corners;
  for (const Prim& p : prims) {
    if (!old_tex.count(p.old_tex)) old_tex[p.old_tex] = texture_of(in, p.old_tex);
    if (!new_tex.count(p.new_tex)) new_tex[p.new_tex] = texture_of(out, p.new_tex);
    auto& oc = old_corners[p.old_tex];
    oc.insert(oc.end(), p.old_uv.begin(), p.old_uv.end());
    auto& nc = new_corners[p.new_tex];
    nc.insert(nc.end(), p.new_uv.begin(), p.new_uv.end());
  }
  std::map<int, SeamMask> old_mask, new_mask;
  for (auto& [t, c] : old_corners)
    old_mask[t] = seam_mask(c, old_tex[t].image.width, old_tex[t].image.height, 2.0);
  for (auto& [t, c] : new_corners)
    new_mask[t] = seam_mask(c, new_tex[t].image.width, new_tex[t].image.height, 2.0);

  std::vector<std::pair<int, int>> tris;  // (prim, triangle)
  std::vector<double> cumulative;
  double total = 0;
  for (std::size_t p = 0; p < prims.size(); ++p) {
    for (std::size_t t = 0; t < prims[p].area.size(); ++t) {
      total += prims[p].area[t];
      tris.push_back({int(p), int(t)});
      cumulative.push_back(total);
    }
  }
  std::mt19937_64 rng(20);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int i = 0; i < n_points; ++i) {
    const double r = uni(rng) * total;
    const std::size_t k = std::min<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin(),
        tris.size() - 1);
    const Prim& p = prims[tris[k].first];
    const int t = tris[k].second;
    double a = uni(rng), b = uni(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const double w[3] = {1 - a - b, a, b};
    UV o = {0, 0}, n = {0, 0};
    for (int c = 0; c < 3; ++c) {
      for (int d = 0; d < 2; ++d) {
        o[d] += w[c] * p.old_uv[3 * t + c][d];
        n[d] += w[c] * p.new_uv[3 * t + c][d];
      }
    }
    ++cc.points;
    if (old_mask[p.old_tex].at(o[0], o[1]) || new_mask[p.new_tex].at(n[0], n[1])) continue;
    const Tex& ot = old_tex[p.old_tex];
    const Tex& nt = new_tex[p.new_tex];
    const auto before = uvimage::sample_bilinear(ot.image, o[0], o[1], ot.s, ot.t);
    const auto after = uvimage::sample_bilinear(nt.image, n[0], n[1], nt.s, nt.t);
    ++cc.compared;
    for (int c = 0; c < 4; ++c) {
      const double d = std::abs(before[c] - after[c]);
      cc.mean[c] += d;
      cc.max = std::max(cc.max, d);
    }
  }
  for (double& m : cc.mean) m /= std::max(1, cc.compared);
  return cc;
}

class BakeColour : public ::testing::TestWithParam<std::string> {};

TEST_P(BakeColour, NewUvsShowTheOldColours) {
  const fs::path src = sample(GetParam());
  ASSERT_TRUE(fs::exists(src)) << src << " missing (tests/data/gltf)";
  // The sanitizer phase (Debug) checks the 12-triangle box; the Release suite all three.
  if (small_tests() && GetParam().rfind("BoxTextured", 0) != 0) {
    GTEST_SKIP() << "UNFOLD_SMALL_TESTS: the Duck and the truck are checked in the Release suite";
  }
  StatusOr<Asset> in = read_asset(src.string());
  StatusOr<Asset> work = read_asset(src.string());
  ASSERT_TRUE(in.ok() && work.ok()) << in.status().ToString();
  UnwrapOptions options;
  options.overwrite = true;
  options.bake = true;
  StatusOr<Json> stats = unwrap_asset(&*work, options);
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  ASSERT_GE((*stats).value("baked_textures", 0), 1) << stats->dump();
  EXPECT_EQ((*stats)["bake_resolution"], 1024);
  const fs::path dir = temp_dir("bake_" + sample_name(src));
  ASSERT_TRUE(write_asset(*work, (dir / "out.glb").string()).ok());
  ASSERT_TRUE(write_asset(*work, (dir / "out.gltf").string()).ok());
  StatusOr<Asset> back = read_asset((dir / "out.glb").string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  // The old images are gone: every image of the file is one of the baked PNGs.
  EXPECT_EQ(back->impl().model.images.size(), (*stats)["bake"]["images"].size());

  const ColourCheck cc = colour_check(*in, *back, *stats, 10000);
  ASSERT_GE(cc.baked_primitives, 1);
  EXPECT_EQ(cc.points, 10000);
  EXPECT_GE(cc.compared, 5000) << "too many points near seams";
  std::printf(
      "bake colour check %s: %d of %d points compared, mean |diff| RGBA %.3f %.3f %.3f %.3f "
      "(/255), max %.1f\n",
      GetParam().c_str(), cc.compared, cc.points, cc.mean[0], cc.mean[1], cc.mean[2], cc.mean[3],
      cc.max);
  for (int c = 0; c < 4; ++c) EXPECT_LT(cc.mean[c], 2.0) << "channel " << c;

  UNFOLD_REQUIRE_NODE_TOOLS();
  for (const char* name : {"out.glb", "out.gltf"}) {
    const Json v = validate(dir / name);
    EXPECT_EQ(v.value("errors", -1), 0) << name << ": " << v.dump();
    EXPECT_EQ(v.value("warnings", -1), 0) << name << ": " << v.dump();
  }
}

INSTANTIATE_TEST_SUITE_P(Samples, BakeColour,
                         ::testing::Values("Duck/glTF-Binary/Duck.glb",
                                           "BoxTextured/glTF-Binary/BoxTextured.glb",
                                           "CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb"),
                         [](const auto& param_info) {
                           return param_info.param.substr(0, param_info.param.find('/'));
                         });

// Without bake the same check fails: the textures no longer fit the new UVs.
TEST(Bake, WithoutBakeTheColoursDoNotMatch) {
  const fs::path src = sample("BoxTextured/glTF-Binary/BoxTextured.glb");
  StatusOr<Asset> in = read_asset(src.string());
  StatusOr<Asset> work = read_asset(src.string());
  ASSERT_TRUE(in.ok() && work.ok());
  UnwrapOptions options;
  options.overwrite = true;
  StatusOr<Json> stats = unwrap_asset(&*work, options);
  ASSERT_TRUE(stats.ok());
  // The materials now sample the old set: point them back at TEXCOORD_0 as a naive overwrite
  // without bake would show the old texture on the new UVs.
  for (auto& mat : work->impl().model.materials)
    mat.pbrMetallicRoughness.baseColorTexture.texCoord = 0;
  const ColourCheck cc = colour_check(*in, *work, *stats, 2000);
  ASSERT_GT(cc.compared, 0);
  std::printf("without bake, BoxTextured: mean |diff| RGB %.1f %.1f %.1f (/255)\n", cc.mean[0],
              cc.mean[1], cc.mean[2]);
  EXPECT_GT(cc.mean[0] + cc.mean[1] + cc.mean[2], 3 * 2.0);
}

// ---- the wrap modes ----

Image pattern(int w, int h) {
  Image img;
  img.width = w;
  img.height = h;
  img.rgba.resize(std::size_t(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &img.rgba[(std::size_t(y) * w + x) * 4];
      p[0] = static_cast<std::uint8_t>(30 * x + 7);
      p[1] = static_cast<std::uint8_t>(50 * y + 3);
      p[2] = static_cast<std::uint8_t>((x * 37 + y * 91) % 256);
      p[3] = 255;
    }
  return img;
}

TEST(Bake, WrapModesOverAnOldRangeLargerThanOne) {
  const Image old = pattern(4, 4);
  // Repeat: u = 1.3 reads what u = 0.3 reads; mirrored: what 0.7 reads; clamp: the last column.
  for (double v : {0.1, 0.4, 0.62}) {
    const auto a = uvimage::sample_bilinear(old, 1.3, v, Wrap::kRepeat, Wrap::kRepeat);
    const auto b = uvimage::sample_bilinear(old, 0.3, v, Wrap::kRepeat, Wrap::kRepeat);
    const auto c = uvimage::sample_bilinear(old, 1.3, v, Wrap::kMirroredRepeat, Wrap::kRepeat);
    const auto d = uvimage::sample_bilinear(old, 0.7, v, Wrap::kMirroredRepeat, Wrap::kRepeat);
    const auto e = uvimage::sample_bilinear(old, 1.3, v, Wrap::kClampToEdge, Wrap::kRepeat);
    const auto f = uvimage::sample_bilinear(old, 0.99, v, Wrap::kClampToEdge, Wrap::kRepeat);
    const auto g = uvimage::sample_bilinear(old, -1.7, v, Wrap::kRepeat, Wrap::kRepeat);
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(a[k], b[k], 1e-9);
      EXPECT_NEAR(c[k], d[k], 1e-9);
      EXPECT_NEAR(e[k], f[k], 1e-9);
      EXPECT_NEAR(g[k], b[k], 1e-9);
    }
  }
  // A quad covering the new image whose old UVs span [0, 3] x [-1, 1]: the old texture tiled
  // three times across and twice down (repeat), or reflected (mirrored).
  uvimage::BakeTriangles quad;
  const UV nc[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const UV oc[4] = {{0, -1}, {3, -1}, {3, 1}, {0, 1}};
  for (int k : {0, 1, 2, 0, 2, 3}) {
    quad.new_uv.push_back(nc[k]);
    quad.old_uv.push_back(oc[k]);
  }
  for (Wrap wrap : {Wrap::kRepeat, Wrap::kMirroredRepeat, Wrap::kClampToEdge}) {
    uvimage::BakeOptions bo;
    bo.width = 48;
    bo.height = 32;
    bo.wrap_s = bo.wrap_t = wrap;
    StatusOr<Image> baked = uvimage::bake_texture(old, {quad}, bo);
    ASSERT_TRUE(baked.ok()) << baked.status().ToString();
    double worst = 0;
    for (int y = 0; y < bo.height; ++y) {
      for (int x = 0; x < bo.width; ++x) {
        const double u = (x + 0.5) / bo.width, v = (y + 0.5) / bo.height;
        const auto want = uvimage::sample_bilinear(old, 3 * u, -1 + 2 * v, wrap, wrap);
        const std::uint8_t* got = &baked->rgba[(std::size_t(y) * bo.width + x) * 4];
        for (int k = 0; k < 4; ++k) worst = std::max(worst, std::abs(want[k] - got[k]));
      }
    }
    EXPECT_LE(worst, 0.5 + 1e-9) << "wrap " << static_cast<int>(wrap);
  }
  // Repeat: the new image's texel at u = 0.5/48 (old u = 1/32 of a tile) equals the one a tile
  // later (x = 16).
  uvimage::BakeOptions bo;
  bo.width = 48;
  bo.height = 32;
  StatusOr<Image> tiled = uvimage::bake_texture(old, {quad}, bo);
  ASSERT_TRUE(tiled.ok());
  for (int y = 0; y < 32; ++y)
    for (int k = 0; k < 4; ++k)
      EXPECT_EQ(tiled->rgba[(std::size_t(y) * 48 + 3) * 4 + k],
                tiled->rgba[(std::size_t(y) * 48 + 19) * 4 + k]);
}

TEST(Bake, GutterIsDilatedAndEveryBilinearTexelWritten) {
  const Image old = pattern(8, 8);
  uvimage::BakeTriangles tri;
  tri.new_uv = {{0.3, 0.3}, {0.7, 0.32}, {0.45, 0.71}};
  tri.old_uv = {{0.1, 0.1}, {0.9, 0.1}, {0.5, 0.9}};
  uvimage::BakeOptions bo;
  bo.width = bo.height = 64;
  bo.gutter = 0;
  StatusOr<Image> bare = uvimage::bake_texture(old, {tri}, bo);
  bo.gutter = 6;
  StatusOr<Image> grown = uvimage::bake_texture(old, {tri}, bo);
  ASSERT_TRUE(bare.ok() && grown.ok());
  auto alpha = [](const Image& im, int x, int y) {
    return im.rgba[(std::size_t(y) * im.width + x) * 4 + 3];
  };
  int bare_n = 0, grown_n = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      bare_n += alpha(*bare, x, y) != 0;
      grown_n += alpha(*grown, x, y) != 0;
    }
  EXPECT_GT(grown_n, bare_n + 6 * 60);
  // Every texel a bilinear lookup inside the triangle reads is written (opaque) without the gutter.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(0, 1);
  for (int i = 0; i < 2000; ++i) {
    double a = uni(rng), b = uni(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const double u = (1 - a - b) * 0.3 + a * 0.7 + b * 0.45,
                 v = (1 - a - b) * 0.3 + a * 0.32 + b * 0.71;
    const auto c = uvimage::sample_bilinear(*bare, u, v, Wrap::kClampToEdge, Wrap::kClampToEdge);
    EXPECT_NEAR(c[3], 255.0, 1e-9) << u << " " << v;
  }
}

// A normal map stays on the old set (noted), and keeps its texture and image: only the unused
// old images are dropped.
TEST(Bake, NormalMapStaysOnTheOldSetAndKeepsItsImage) {
  StatusOr<Asset> a = read_asset(sample("BoxTextured/glTF-Binary/BoxTextured.glb").string());
  ASSERT_TRUE(a.ok());
  a->impl().model.materials[0].normalTexture.index = 0;  // the colour texture as a "normal map"
  UnwrapOptions options;
  options.overwrite = options.bake = true;
  options.atlas.packing.resolution = 128;
  StatusOr<Json> s = unwrap_asset(&*a, options);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ((*s)["baked_textures"], 1);
  EXPECT_EQ((*s)["bake"]["dropped_images"], 0);
  bool noted = false;
  for (const auto& n : (*s)["notes"])
    noted |= n.get<std::string>().find("normalTexture") != std::string::npos;
  EXPECT_TRUE(noted) << (*s)["notes"].dump();
  const tinygltf::Model& m = a->impl().model;
  ASSERT_EQ(m.images.size(), 2u);
  ASSERT_EQ(m.textures.size(), 2u);
  const int slot = (*s)["meshes"][0]["primitives"][0]["old_texcoord_0_moved_to"];
  const tinygltf::Material& mat = m.materials[m.meshes[0].primitives[0].material];
  EXPECT_EQ(mat.normalTexture.texCoord, slot);
  EXPECT_EQ(mat.pbrMetallicRoughness.baseColorTexture.texCoord, 0);
  EXPECT_NE(mat.normalTexture.index, mat.pbrMetallicRoughness.baseColorTexture.index);
  EXPECT_EQ(m.textures[mat.normalTexture.index].source, 0);  // the old image
  const fs::path dir = temp_dir("bake_normal");
  ASSERT_TRUE(write_asset(*a, (dir / "out.glb").string()).ok());
  UNFOLD_REQUIRE_NODE_TOOLS();
  const Json v = validate(dir / "out.glb");
  EXPECT_EQ(v.value("errors", -1), 0) << v.dump();
}

// ---- errors ----

TEST(Bake, NeedsOverwrite) {
  StatusOr<Asset> a = read_asset(sample("BoxTextured/glTF-Binary/BoxTextured.glb").string());
  ASSERT_TRUE(a.ok());
  UnwrapOptions options;
  options.bake = true;
  StatusOr<Json> s = unwrap_asset(&*a, options);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("overwrite"), std::string::npos) << s.status().ToString();
}

TEST(Bake, OverTheByteBudgetIsRefusedBeforeBaking) {
  StatusOr<Asset> a = read_asset(sample("BoxTextured/glTF-Binary/BoxTextured.glb").string());
  ASSERT_TRUE(a.ok());
  UnwrapOptions options;
  options.overwrite = options.bake = true;
  options.max_bake_bytes = 1 << 20;  // 1 MiB: a 1024^2 RGBA image is 4
  StatusOr<Json> s = unwrap_asset(&*a, options);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("packing.resolution"), std::string::npos)
      << s.status().ToString();
}

TEST(Bake, TextureTransformIsRefused) {
  StatusOr<Asset> a = read_asset(sample("BoxTextured/glTF-Binary/BoxTextured.glb").string());
  ASSERT_TRUE(a.ok());
  a->impl()
      .model.materials[0]
      .pbrMetallicRoughness.baseColorTexture.extensions["KHR_texture_transform"] = tinygltf::Value(
      tinygltf::Value::Object{{"scale", tinygltf::Value(tinygltf::Value::Array{
                                            tinygltf::Value(2.0), tinygltf::Value(2.0)})}});
  UnwrapOptions options;
  options.overwrite = options.bake = true;
  StatusOr<Json> s = unwrap_asset(&*a, options);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kUnsupported);
  EXPECT_NE(s.status().message().find("KHR_texture_transform"), std::string::npos);
}

void put_be32(std::string* s, std::uint32_t v) {
  for (int k = 3; k >= 0; --k) s->push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
// A PNG signature and an IHDR chunk (valid CRC) claiming w x h RGBA8, then nothing.
std::string png_header(std::uint32_t w, std::uint32_t h) {
  std::string s = "\x89PNG\r\n\x1a\n";
  std::string body = "IHDR";
  put_be32(&body, w);
  put_be32(&body, h);
  body += std::string("\x08\x06\x00\x00\x00", 5);
  put_be32(&s, 13);
  s += body;
  put_be32(&s, static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()),
                                                static_cast<uInt>(body.size()))));
  return s;
}

// Replaces image 0 of the asset by `bytes` (as a data URI image).
void replace_image(Asset* a, const std::string& bytes) {
  auto& impl = a->impl();
  impl.model.images[0].bufferView = -1;
  impl.images[0].origin = ImageOrigin::kDataUri;
  impl.images[0].bytes.assign(bytes.begin(), bytes.end());
}

TEST(Bake, CorruptOrOversizedImageIsAClearError) {
  const std::string good =
      image_bytes(*read_asset(sample("BoxTextured/glTF-Binary/BoxTextured.glb").string()), 0);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {png_header(100000, 100000), "exceeds the limit"},
      {png_header(9000, 16), "exceeds the limit"},
      {good.substr(0, good.size() / 2), "PNG"},
      {good.substr(0, 40), "PNG"},
      {std::string("\xFF\xD8\xFF\xE0garbage", 11), "JPEG"},
      {"GIF89a....", "neither PNG nor JPEG"},
  };
  for (const auto& [bytes, want] : cases) {
    StatusOr<Asset> a = read_asset(sample("BoxTextured/glTF-Binary/BoxTextured.glb").string());
    ASSERT_TRUE(a.ok());
    replace_image(&*a, bytes);
    UnwrapOptions options;
    options.overwrite = options.bake = true;
    options.atlas.packing.resolution = 64;
    StatusOr<Json> s = unwrap_asset(&*a, options);
    ASSERT_FALSE(s.ok()) << want;
    EXPECT_NE(s.status().message().find(want), std::string::npos) << s.status().ToString();
    EXPECT_NE(s.status().message().find("bake: image 0"), std::string::npos)
        << s.status().ToString();
  }
}

// A JPEG written by libjpeg itself (quality 95), decoded back to RGBA close to the pattern.
std::string encode_jpeg(const Image& img) {
  jpeg_compress_struct c;
  jpeg_error_mgr err;
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &buf, &size);
  c.image_width = static_cast<JDIMENSION>(img.width);
  c.image_height = static_cast<JDIMENSION>(img.height);
  c.input_components = 4;
  c.in_color_space = JCS_EXT_RGBA;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, 95, TRUE);
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row =
        const_cast<unsigned char*>(&img.rgba[std::size_t(c.next_scanline) * img.width * 4]);
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  std::string out(reinterpret_cast<char*>(buf), size);
  jpeg_destroy_compress(&c);
  std::free(buf);
  return out;
}

TEST(ImageDecode, JpegDecodesAndTruncatedJpegIsAnError) {
  Image flat;
  flat.width = 32;
  flat.height = 16;
  flat.rgba.assign(32 * 16 * 4, 0);
  for (std::size_t i = 0; i < flat.rgba.size(); i += 4) {
    flat.rgba[i] = 200;
    flat.rgba[i + 1] = 120;
    flat.rgba[i + 2] = 40;
    flat.rgba[i + 3] = 255;
  }
  const std::string jpg = encode_jpeg(flat);
  StatusOr<Image> back = uvimage::decode_image(jpg);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->width, 32);
  ASSERT_EQ(back->height, 16);
  for (std::size_t i = 0; i < back->rgba.size(); ++i) {
    EXPECT_NEAR(back->rgba[i], flat.rgba[i], 3) << i;
    if (::testing::Test::HasFailure()) break;
  }
  uvimage::DecodeLimits tight;
  tight.max_side = 16;
  StatusOr<Image> over = uvimage::decode_image(jpg, tight);
  ASSERT_FALSE(over.ok());
  EXPECT_NE(over.status().message().find("exceeds the limit"), std::string::npos);
  // Cut short: libjpeg warns and pads a truncated scan; a cut header is an error.
  EXPECT_FALSE(uvimage::decode_image(jpg.substr(0, 30)).ok());
  (void)uvimage::decode_image(jpg.substr(0, jpg.size() / 2));  // no crash, whatever it returns
}

// Truncated and byte-flipped PNGs and JPEGs (header dimensions included) decode or fail with a
// Status, never crash (the sanitizer phase runs this too).
TEST(ImageDecode, MutatedBytesNeverCrash) {
  StatusOr<Asset> box = read_asset(sample("BoxTextured/glTF-Binary/BoxTextured.glb").string());
  ASSERT_TRUE(box.ok());
  const std::string png = image_bytes(*box, 0);
  StatusOr<Image> decoded = uvimage::decode_image(png);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  for (const std::string& good : {png, encode_jpeg(*decoded)}) {
    std::mt19937 rng(7);
    int failed = 0;
    for (int i = 0; i < 300; ++i) {
      std::string b = good;
      if (i % 3 == 0) {
        b.resize(rng() % b.size());
      } else {
        for (int k = 0; k < 1 + int(rng() % 8); ++k) b[rng() % b.size()] = static_cast<char>(rng());
        if (i % 3 == 2) b[16 + rng() % 8] = static_cast<char>(rng());
      }
      StatusOr<Image> r = uvimage::decode_image(b);
      if (!r.ok()) {
        ++failed;
        EXPECT_FALSE(r.status().message().empty());
      } else {
        EXPECT_EQ(r->rgba.size(), std::size_t(r->width) * r->height * 4);
      }
    }
    EXPECT_GT(failed, 0);
  }
}

TEST(ImageDecode, PngRoundTripAndBadBytes) {
  const Image img = pattern(5, 3);
  StatusOr<Image> back = uvimage::decode_image(uvimage::encode_png(img));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->width, 5);
  EXPECT_EQ(back->height, 3);
  EXPECT_EQ(back->rgba, img.rgba);
  for (const std::string& bad :
       {std::string(), std::string("\x89PNG"), png_header(0, 5), png_header(16, 16)}) {
    EXPECT_FALSE(uvimage::decode_image(bad).ok());
  }
  uvimage::DecodeLimits tight;
  tight.max_bytes = 4 * 4 * 4;
  EXPECT_FALSE(uvimage::decode_image(uvimage::encode_png(pattern(5, 5)), tight).ok());
}

}  // namespace
}  // namespace unfold::gltf::test
