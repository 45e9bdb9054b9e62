// Voxel readers (.vox, .vol) on generated files and the shared MagicaVoxel models, their
// robustness on truncated and corrupted bytes, and the textured surfel GLB (Khronos validator,
// texture read back).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>

#include "../corpus.h"
#include "digital_test_util.h"
#include "vox_test_files.h"
#include "gltf_test_util.h"
#include "unfold/digital.h"
#include "unfold/parameterize.h"
#include "unfold/voxel/surfel_gltf.h"
#include "unfold/voxel/voxel_io.h"
#include "unfold/voxel/voxel_unwrap.h"

namespace unfold::voxel {
namespace {

namespace fs = std::filesystem;
using gltf::test::Json;

// Two models (2x2x2 cube, colour 1; one voxel, colour 3) placed by the scene graph: root nTRN 0
// -> nGRP 1 -> {nTRN 2 (_t "10 0 0") -> nSHP 3 (model 0), nTRN 4 (_t "-10 0 0") -> nSHP 5 (model 1)};
// a MATL chunk and an unknown chunk to skip, and an RGBA palette.
std::string two_model_vox(bool with_palette = true) {
  std::string c;
  std::string pack;
  put_i32(&pack, 2);
  c += chunk("PACK", pack);
  c += size_chunk(2, 2, 2);
  std::vector<std::array<int, 4>> cube;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x) cube.push_back({x, y, z, 1});
  c += xyzi_chunk(cube);
  c += size_chunk(1, 1, 1);
  c += xyzi_chunk({{0, 0, 0, 3}});
  auto i32 = [](int v) {
    std::string s;
    put_i32(&s, v);
    return s;
  };
  auto trn = [&](int id, int child, const std::string& t) {
    std::vector<std::pair<std::string, std::string>> frame;
    if (!t.empty()) frame.push_back({"_t", t});
    return chunk("nTRN", i32(id) + dict({}) + i32(child) + i32(-1) + i32(0) + i32(1) + dict(frame));
  };
  c += trn(0, 1, "");
  c += chunk("nGRP", i32(1) + dict({}) + i32(2) + i32(2) + i32(4));
  c += trn(2, 3, "10 0 0");
  c += chunk("nSHP", i32(3) + dict({}) + i32(1) + i32(0) + dict({}));
  c += trn(4, 5, "-10 0 0");
  c += chunk("nSHP", i32(5) + dict({}) + i32(1) + i32(1) + dict({}));
  c += chunk("MATL", i32(1) + dict({{"_type", "_diffuse"}}));
  c += chunk("ZZZZ", "whatever", chunk("SUBC", "x"));
  if (with_palette) {
    std::string rgba;
    for (int i = 0; i < 256; ++i) rgba += std::string{static_cast<char>(i), static_cast<char>(255 - i), 7, static_cast<char>(255)};
    c += chunk("RGBA", rgba);
  }
  return vox_file(c);
}

TEST(Vox, TwoModelsPlacedByTheSceneGraph) {
  auto m = read_vox(two_model_vox());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->models, 2);
  // Model 0 (2^3, pivot 1) at x = 10 - 1 .. 10; model 1 (pivot 0) at x = -10: 21 wide.
  EXPECT_EQ(m->volume.size[0], 21);
  EXPECT_EQ(m->volume.size[1], 2);
  EXPECT_EQ(m->volume.size[2], 2);
  int filled = 0;
  for (auto v : m->volume.values) filled += v != 0;
  EXPECT_EQ(filled, 9);
  EXPECT_EQ(m->volume.at(0, 1, 1), 3);   // the single voxel, colour 3, at world (-10, 0, 0)
  EXPECT_EQ(m->volume.at(19, 0, 0), 1);  // the cube
  // RGBA entry k is the colour of index k + 1.
  EXPECT_EQ(m->palette[1], (Rgba{0, 255, 7, 255}));
  EXPECT_EQ(m->palette[3], (Rgba{2, 253, 7, 255}));
  ASSERT_FALSE(m->notes.empty());
  EXPECT_NE(m->notes[0].find("MATL"), std::string::npos);
  auto s = digital::extract_surfels(m->volume);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->mesh.num_faces(), 24u + 6u);
}

TEST(Vox, DefaultPaletteWithoutRgba) {
  auto m = read_vox(two_model_vox(false));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  const auto& p = default_vox_palette();
  EXPECT_EQ(m->palette[1], p[1]);
  // MagicaVoxel's default (0xAABBGGRR): index 1 white, 6 = 0xff00ffff, 215 = 0xff330000, then
  // the red ramp from 0xff0000ee and the grey ramp down to 0xff111111.
  EXPECT_EQ(p[1], (Rgba{0xff, 0xff, 0xff, 0xff}));
  EXPECT_EQ(p[6], (Rgba{0xff, 0xff, 0x00, 0xff}));
  EXPECT_EQ(p[215], (Rgba{0x00, 0x00, 0x33, 0xff}));
  EXPECT_EQ(p[216], (Rgba{0xee, 0x00, 0x00, 0xff}));
  EXPECT_EQ(p[255], (Rgba{0x11, 0x11, 0x11, 0xff}));
}

TEST(Vox, CorpusModelsReadAsClosedSurfels) {
  int files = 0;
  for (const std::string& name : corpus::files("voxel", {".vox"})) {
    const fs::path path = corpus::path("voxel/" + name);
    ++files;
    auto m = read_voxel_file(path.string());
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    auto s = digital::extract_surfels(m->volume);
    ASSERT_TRUE(s.ok());
    EXPECT_GT(s->mesh.num_faces(), 100u) << path;
    EXPECT_TRUE(digital::is_digital_surface(s->mesh));
    EXPECT_EQ(s->multi_edges, 0) << path;
    EXPECT_EQ(digital::testing::manifold_defect(s->mesh), "") << path;
    std::printf("%s: %d model(s), grid %dx%dx%d, %zu surfels, %d multi-edges\n", name.c_str(), m->models,
                m->volume.size[0], m->volume.size[1], m->volume.size[2], s->mesh.num_faces(), s->multi_edges);
  }
  // tests/data's five, and the four of the optional corpus when it is there.
  EXPECT_EQ(files, corpus::optional_present() ? 9 : 5);
}

// The scene graph of tests/data/voxel/scene.vox: a 30 x 10 x 2 plate (600 voxels), the same tree
// (104 voxels) twice, once turned a quarter about z, and a rock (39), placed by their nTRN frames
// apart from one another: the merged grid holds all 847, the plate at z -1..0 and the trees up to
// z 11 (tests/data/make_standins.py works the placement out).
TEST(Vox, SceneGraphPlacesEveryModel) {
  auto m = read_voxel_file(corpus::path("voxel/scene.vox").string());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->models, 4);  // the tree is instanced twice
  EXPECT_EQ(m->volume.size[0], 30);
  EXPECT_EQ(m->volume.size[1], 10);
  EXPECT_EQ(m->volume.size[2], 13);
  EXPECT_EQ(std::count_if(m->volume.values.begin(), m->volume.values.end(), [](std::uint8_t v) { return v != 0; }),
            847);
}

// Every prefix and many random corruptions of a valid file: an error or a valid model, never a
// crash or an out-of-bounds read (the sanitizer run checks the latter).
template <class Reader>
void fuzz_reader(const std::string& good, Reader read, int corruptions) {
  ASSERT_TRUE(read(good).ok());
  for (std::size_t n = 0; n < good.size(); ++n) {
    auto m = read(good.substr(0, n));
    if (!m.ok()) {
      EXPECT_FALSE(m.status().message().empty());
    }
  }
  std::mt19937 rng(11);
  for (int k = 0; k < corruptions; ++k) {
    std::string bad = good;
    const int flips = 1 + k % 4;
    for (int f = 0; f < flips; ++f) bad[rng() % bad.size()] = static_cast<char>(rng() & 0xff);
    auto m = read(bad);
    if (m.ok()) {
      EXPECT_TRUE(m->volume.Validate().ok());
    }
  }
}

TEST(Vox, TruncatedAndCorruptFilesGiveErrors) {
  const std::string good = two_model_vox();
  fuzz_reader(good, [](const std::string& b) { return read_vox(b); }, 3000);
  auto m = read_vox(good.substr(0, 30));
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidMesh);
  EXPECT_NE(m.status().message().find("vox:"), std::string::npos);
  EXPECT_FALSE(read_vox("VOX ").ok());
  EXPECT_FALSE(read_vox("PLY whatever").ok());
  // A voxel outside its model's size.
  EXPECT_FALSE(read_vox(vox_file(size_chunk(1, 1, 1) + xyzi_chunk({{1, 0, 0, 1}}))).ok());
  // A scene graph that reuses a node many times at every level (and loops): refused, not run.
  {
    std::string c = size_chunk(1, 1, 1) + xyzi_chunk({{0, 0, 0, 1}});
    std::string grp;
    put_i32(&grp, 0);
    grp += dict({});
    put_i32(&grp, 50);
    for (int k = 0; k < 50; ++k) put_i32(&grp, 0);  // 50 children, all node 0 itself
    c += chunk("nGRP", grp);
    auto loop = read_vox(vox_file(c));
    ASSERT_FALSE(loop.ok());
    EXPECT_NE(loop.status().message().find("scene graph"), std::string::npos) << loop.status().message();
  }
  // A huge claimed voxel count.
  std::string xyzi;
  put_i32(&xyzi, 1 << 30);
  EXPECT_FALSE(read_vox(vox_file(size_chunk(1, 1, 1) + chunk("XYZI", xyzi))).ok());
}

// ---- .vol ----

TEST(Vol, DigitisedBallRoundTrip) {
  const digital::VoxelVolume ball = digital::testing::digitised_ball(5, digital::testing::ball_centre(5));
  auto m = read_vol(vol_file(ball));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->volume.size, ball.size);
  for (std::size_t k = 0; k < ball.values.size(); ++k) ASSERT_EQ(m->volume.values[k] != 0, ball.values[k] != 0);
  auto a = digital::extract_surfels(ball), b = digital::extract_surfels(m->volume);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->mesh.num_faces(), b->mesh.num_faces());
  // Alpha-Color 255: the complement (the object is where the bytes are 0).
  std::string inverted = vol_file(ball);
  inverted.replace(inverted.find("Alpha-Color: 0"), 14, "Alpha-Color: 255");
  auto c = read_vol(inverted);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->volume.values[0] != 0, true);
}

TEST(Vol, TruncatedAndCorruptFilesGiveErrors) {
  const digital::VoxelVolume ball = digital::testing::digitised_ball(2, digital::testing::ball_centre(2));
  const std::string good = vol_file(ball);
  fuzz_reader(good, [](const std::string& b) { return read_vol(b); }, 2000);
  auto missing = read_vol("X: 2\nY: 2\n.\n12345678");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("Z"), std::string::npos);
  auto truncated = read_vol("X: 4\nY: 4\nZ: 4\n.\nabc");
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.status().message().find("truncated"), std::string::npos);
  EXPECT_FALSE(read_vol("X: -4\nY: 4\nZ: 4\n.\n").ok());
  EXPECT_FALSE(read_vol("X: 99999999999\nY: 4\nZ: 4\n.\n").ok());
  EXPECT_EQ(read_vol("X: 1\nY: 1\nZ: 1\nVersion: 3\n.\n\x01").status().code(), StatusCode::kUnsupported);
  EXPECT_EQ(read_vol("X: 1\nY: 1\nZ: 1\nVoxel-Size: 1 2 1\n.\n\x01").status().code(), StatusCode::kUnsupported);
  EXPECT_FALSE(read_vol("no header at all").ok());
  EXPECT_FALSE(read_voxel_file("/nonexistent/file.vol").ok());
}

// ---- the textured GLB of a parameterized surfel cap ----

Json glb_json(const std::string& glb, std::string* bin) {
  std::uint32_t jlen = 0;
  std::memcpy(&jlen, glb.data() + 12, 4);
  *bin = glb.substr(20 + jlen + 8);
  return Json::parse(glb.substr(20, jlen));
}

TEST(SurfelGlb, TexturedCapValidatesAndShowsTheVoxelColours) {
  // A cap whose voxels are coloured by height band (palette indices 1..4).
  const double r = 8;
  const Vec3d c = digital::testing::ball_centre(r);
  digital::VoxelVolume v = digital::testing::digitised_ball(r, c, true);
  for (int z = 0; z < v.size[2]; ++z)
    for (int y = 0; y < v.size[1]; ++y)
      for (int x = 0; x < v.size[0]; ++x)
        if (v.filled(x, y, z)) v.values[v.index(x, y, z)] = static_cast<std::uint8_t>(1 + (z / 2) % 4);
  digital::ExtractOptions eo;
  eo.clip_axis = 2;
  eo.clip_below = c[2] + 0.25;
  auto s = digital::extract_surfels(v, eo);
  ASSERT_TRUE(s.ok());
  auto p = parameterize(s->mesh, ParameterizeOptions{});
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  ASSERT_EQ(p->metrics.flipped_faces, 0);
  const std::array<Rgba, 5> colours = {Rgba{0, 0, 0, 0}, Rgba{255, 0, 0, 255}, Rgba{0, 255, 0, 255},
                                       Rgba{0, 0, 255, 255}, Rgba{255, 255, 0, 255}};
  std::vector<Rgba> face_colours;
  for (const auto& fv : s->face_voxel) face_colours.push_back(colours[v.at(fv[0], fv[1], fv[2])]);
  auto glb = encode_surfel_glb(s->mesh, p->uv, face_colours);
  ASSERT_TRUE(glb.ok()) << glb.status().ToString();

  // Read the texture back: at each face's UV centroid the texel has the face's colour.
  std::string bin;
  const Json doc = glb_json(*glb, &bin);
  ASSERT_EQ(doc["images"].size(), 1u);
  const Json& view = doc["bufferViews"][doc["images"][0]["bufferView"].get<int>()];
  auto img = decode_png(bin.substr(view["byteOffset"].get<std::size_t>(), view["byteLength"].get<std::size_t>()));
  ASSERT_TRUE(img.ok()) << img.status().ToString();
  const std::vector<Vec2d> tc = normalized_texcoords(p->uv, SurfelGlbOptions{}.margin);
  int matching = 0;
  for (std::size_t f = 0; f < s->mesh.num_faces(); ++f) {
    const int* q = s->mesh.face_begin(f);
    double u = 0, t = 0;
    for (int k = 0; k < 4; ++k) {
      u += 0.25 * tc[q[k]][0];
      t += 0.25 * tc[q[k]][1];
    }
    const int x = std::min(img->width - 1, static_cast<int>(u * img->width));
    const int y = std::min(img->height - 1, static_cast<int>(t * img->height));
    matching += std::memcmp(&img->rgba[4 * (static_cast<std::size_t>(y) * img->width + x)], face_colours[f].data(), 4) == 0;
  }
  // Surfels thinner than a texel may lose their centre texel to a neighbour: allow 2%.
  EXPECT_GE(matching, static_cast<int>(0.98 * s->mesh.num_faces())) << matching << " of " << s->mesh.num_faces();

  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = gltf::test::temp_dir("surfel_glb");
  const fs::path file = dir / "cap.glb";
  gltf::test::write_file(file, *glb);
  const Json report = gltf::test::validate(file);
  EXPECT_EQ(report["errors"], 0) << report.dump();
  EXPECT_EQ(report["warnings"], 0) << report.dump();
}

TEST(SurfelGlb, BadArgumentsAreRefused) {
  const digital::SurfelMesh cap = digital::testing::digitised_cap(3);
  std::vector<Vec2d> uv(cap.mesh.num_vertices(), Vec2d{0, 0});
  EXPECT_FALSE(encode_surfel_glb(cap.mesh, std::vector<Vec2d>(3), {}).ok());
  EXPECT_FALSE(encode_surfel_glb(cap.mesh, uv, std::vector<Rgba>(2)).ok());
  uv[0][0] = std::nan("");
  EXPECT_FALSE(encode_surfel_glb(cap.mesh, uv, {}).ok());
  EXPECT_FALSE(decode_png("not a png").ok());
  // Atlas UVs kept as they are: they must lie in [0,1]^2; gutter and texture size are checked.
  SurfelGlbOptions atlas;
  atlas.normalize_uv = false;
  std::vector<Vec2d> inside(cap.mesh.num_vertices(), Vec2d{0.5, 0.5});
  EXPECT_TRUE(encode_surfel_glb(cap.mesh, inside, {}, atlas).ok());
  inside[1] = {1.25, 0.5};
  EXPECT_EQ(encode_surfel_glb(cap.mesh, inside, {}, atlas).status().code(), StatusCode::kInvalidArgument);
  inside[1] = {0.5, 0.5};
  atlas.gutter_texels = -1;
  EXPECT_EQ(encode_surfel_glb(cap.mesh, inside, {}, atlas).status().code(), StatusCode::kInvalidArgument);
  atlas.gutter_texels = 4;
  atlas.texture_size = 1 << 20;
  EXPECT_EQ(encode_surfel_glb(cap.mesh, inside, {}, atlas).status().code(), StatusCode::kInvalidArgument);
}

// The bake: each face fills its triangles; a face smaller than a texel still owns the texel under
// its UV centre; the gutter grows colours exactly `gutter` texels (4-neighbour steps) outward.
TEST(SurfelGlb, BakeCentreTexelAndGutter) {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {3, 0, 0}, {3, 1, 0}, {2, 1, 0}};
  m.add_face({0, 1, 2, 3});
  m.add_face({4, 5, 6, 7});
  const int size = 32;
  // Face 0: a square of 8 x 8 texels; face 1: a speck inside one texel (no texel centre in it).
  std::vector<Vec2d> tc = {{4.0 / size, 4.0 / size}, {12.0 / size, 4.0 / size}, {12.0 / size, 12.0 / size},
                           {4.0 / size, 12.0 / size}, {20.1 / size, 20.1 / size}, {20.3 / size, 20.1 / size},
                           {20.3 / size, 20.3 / size}, {20.1 / size, 20.3 / size}};
  const std::vector<Rgba> colours = {Rgba{200, 10, 10, 255}, Rgba{10, 200, 10, 255}};
  const Image img = bake_face_colors(m, tc, colours, size, 2);
  auto at = [&](int x, int y) { return Rgba{img.rgba[4 * (y * size + x)], img.rgba[4 * (y * size + x) + 1],
                                            img.rgba[4 * (y * size + x) + 2], img.rgba[4 * (y * size + x) + 3]}; };
  EXPECT_EQ(at(8, 8), colours[0]);
  EXPECT_EQ(at(20, 20), colours[1]);
  EXPECT_EQ(at(13, 8), colours[0]);     // gutter step 2
  EXPECT_EQ(at(3, 8), colours[0]);
  EXPECT_EQ(at(14, 8)[3], 0);           // step 3: background
  EXPECT_EQ(at(8, 2), colours[0]);
  EXPECT_EQ(at(8, 1)[3], 0);
}

using Clock = std::chrono::steady_clock;

StatusOr<VoxelModel> read_robot() {
  return read_voxel_file(corpus::path("voxel/robot.vox").string());
}

// The voxel path stops at any of its progress reports (surfels through the atlas, the bake and
// the PNG) with kCancelled.
TEST(VoxelCancel, StopAtAnyReportGivesCancelled) {
  StatusOr<VoxelModel> model = read_robot();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  auto run = [&](const ProgressCallback& progress) -> Status {
    StatusOr<VoxelUnwrap> unwrap = unwrap_voxels(*model, {}, progress);
    if (!unwrap.ok()) return unwrap.status();
    return voxel_glb(*model, *unwrap, progress).status();
  };
  int total = 0;
  std::set<Stage> stages;
  ASSERT_TRUE(run([&](const Progress& p) {
                ++total;
                stages.insert(p.stage);
                return true;
              }).ok());
  for (Stage s : {Stage::kCharting, Stage::kPacking, Stage::kBaking, Stage::kEncoding})
    EXPECT_TRUE(stages.count(s)) << StageName(s);
  for (int k = 0; k < 8; ++k) {
    // (Up to 90% of the reports: the ~50 ms ones of the long loops vary from run to run.)
    const int n = 1 + static_cast<int>(static_cast<long>(total * 9 / 10) * k / 7);
    int calls = 0;
    const Status s = run([&](const Progress&) { return ++calls < n; });
    EXPECT_EQ(s.code(), StatusCode::kCancelled) << "stop at report " << n << " of " << total << ": " << s.ToString();
  }
}

// The measured case: a 2 KB .vox at packing 16384 x 16384, padding 64 ran 50 s of packing and
// 100 s of baking without a report. A cancel 0.5 s in stops each within a second.
TEST(VoxelCancel, LargeAtlasAndTextureStopWithinASecond) {
  // A timing threshold on a 16384^2 packing: Release only (the sanitizer phase sets
  // UNFOLD_SMALL_TESTS; StopAtAnyReportGivesCancelled covers the logic there).
  if (std::getenv("UNFOLD_SMALL_TESTS") != nullptr) GTEST_SKIP() << "timing test (UNFOLD_SMALL_TESTS=1)";
  StatusOr<VoxelModel> model = read_robot();
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  VoxelUnwrapOptions options;
  options.atlas_resolution_given = true;
  options.atlas.packing.resolution = 16384;
  options.atlas.packing.padding = 64;
  // Each stop comes half a second into the long stage (whatever the machine's load made of the
  // stages before it); the time measured is from that stop to the return.
  std::optional<Clock::time_point> stage_since, stopped_at;
  Stage last = Stage::kValidating;
  Stage long_stage = Stage::kPacking;
  auto cancel_half_a_second_in = [&](const Progress& p) {
    last = p.stage;
    if (p.stage == long_stage && !stage_since) stage_since = Clock::now();
    if (!stage_since || Clock::now() - *stage_since < std::chrono::milliseconds(500)) return true;
    if (!stopped_at) stopped_at = Clock::now();
    return false;
  };
  auto since_stop = [&] { return std::chrono::duration<double>(Clock::now() - *stopped_at).count(); };
  StatusOr<VoxelUnwrap> packing = unwrap_voxels(*model, options, cancel_half_a_second_in);
  ASSERT_FALSE(packing.ok()) << "finished before half a second of packing";
  ASSERT_TRUE(stopped_at.has_value());
  double took = since_stop();
  EXPECT_EQ(packing.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(last, Stage::kPacking) << StageName(last);
  EXPECT_LT(took, 1.0) << "after the stop";

  // The texture: unwrapped at the default size, baked at 8192 texels with a 64-texel gutter
  // (64 passes over 67M texels; 16384 would take 1.6 GB here).
  StatusOr<VoxelUnwrap> unwrap = unwrap_voxels(*model, {});
  ASSERT_TRUE(unwrap.ok()) << unwrap.status().ToString();
  ASSERT_TRUE(unwrap->atlas.has_value());
  unwrap->atlas_resolution = 8192;
  unwrap->atlas_padding = 64;
  stage_since.reset();
  stopped_at.reset();
  long_stage = Stage::kBaking;
  StatusOr<std::string> glb = voxel_glb(*model, *unwrap, cancel_half_a_second_in);
  ASSERT_FALSE(glb.ok()) << "finished before half a second of baking";
  ASSERT_TRUE(stopped_at.has_value());
  took = since_stop();
  EXPECT_EQ(glb.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(last, Stage::kBaking);
  EXPECT_LT(took, 1.5) << "after the stop (freeing the 8192^2 buffers takes part of it)";
}

}  // namespace
}  // namespace unfold::voxel
