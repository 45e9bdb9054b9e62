// The `unfold` CLI with glTF assets: .glb / .gltf in and out, --embed, --draco / --no-draco,
// the "overwrite" option, exit codes (0 when an asset was written, 3 when nothing could be
// read, 2 for bad usage).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "gltf_test_util.h"
#include "unfold/layout_defects.h"

namespace unfold::gltf::test {
namespace {

const std::string kUnfold = UNFOLD_BIN_DIR "/unfold";
// A corpus sample ("Duck/glTF-Binary/Duck.glb"; tests/corpus.h).
fs::path sample(const std::string& rel) { return corpus::path("gltf/" + rel); }

// Closed samples, each an atlas: the sphere of tests/data, and the Duck of the optional corpus.
std::vector<fs::path> closed_samples() {
  std::vector<fs::path> out = {sample("AnimatedMorphSphere/glTF-Binary/AnimatedMorphSphere.glb")};
  if (corpus::optional_present()) out.push_back(sample("Duck/glTF-Binary/Duck.glb"));
  return out;
}

struct CliRun {
  int rc;
  std::string out, err;
};

CliRun run_unfold(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  CliRun r;
  r.out = run_capture(kUnfold + " " + args + " -q 2>" + err.string(), &r.rc);
  r.err = read_file(err);
  return r;
}

TEST(GltfCli, GlbInGlbOutWithStats) {
  const fs::path dir = temp_dir("cli_glb");
  write_file(dir / "disc.glb", make_disc_glb());
  const CliRun r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "out.glb").string(), dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  const Json stats = Json::parse(r.out, nullptr, false);
  ASSERT_TRUE(stats.is_object()) << r.out;
  for (const char* key : {"faces", "vertices", "angle_error_mean_rad", "stretch_l2", "iterations",
                          "termination", "energy", "time_ms", "notes", "asset", "meshes"}) {
    EXPECT_TRUE(stats.contains(key)) << key;
  }
  EXPECT_EQ(stats["asset"]["parameterized_primitives"], 2);
  EXPECT_TRUE(read_asset((dir / "out.glb").string()).ok());
}

TEST(GltfCli, NonDiscSamplesBecomeAnAtlasAndExitZero) {
  const fs::path dir = temp_dir("cli_closed");
  for (const fs::path& src : closed_samples()) {
    ASSERT_TRUE(fs::exists(src)) << src << " missing (the test corpus)";
    const CliRun r = run_unfold(src.string() + " -o " + (dir / "closed.glb").string(), dir);
    ASSERT_EQ(r.rc, 0) << src << ": " << r.err;
    const Json stats = Json::parse(r.out);
    EXPECT_EQ(stats["meshes"][0]["primitives"][0]["status"], "parameterized") << src;
    EXPECT_GE(stats["charts"].get<int>(), 2) << src;
    EXPECT_EQ(stats["flipped_faces"], 0) << src;  // overlaps: rasterised in tests/atlas/atlas_gltf_test.cc
  }
}

// The same input and options give the same bytes (the stats embedded in the mesh extras carry
// no timings), for a disc and for an atlas.
TEST(GltfCli, SameInputSameBytes) {
  const fs::path dir = temp_dir("cli_same_bytes");
  write_file(dir / "disc.glb", make_disc_glb());
  std::vector<fs::path> inputs{dir / "disc.glb", sample("CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb")};
  for (const fs::path& closed : closed_samples()) inputs.push_back(closed);
  for (const fs::path& in : inputs) ASSERT_TRUE(fs::exists(in)) << in << " missing (the test corpus)";
  // The atlases lay out their charts on 3 threads, then on one: the same bytes.
  const char* threads[3] = {"", " --threads 3", " --threads 1"};
  for (const fs::path& in : inputs) {
    std::string bytes[3];
    for (int k = 0; k < 3; ++k) {
      const fs::path out = dir / ("out" + std::to_string(k) + ".glb");
      const CliRun r = run_unfold(in.string() + " -o " + out.string() + threads[k], dir);
      ASSERT_EQ(r.rc, 0) << r.err;
      bytes[k] = read_file(out);
    }
    EXPECT_FALSE(bytes[0].empty());
    EXPECT_TRUE(bytes[0] == bytes[1]) << in << ": outputs differ between two runs (default and 3 threads)";
    EXPECT_TRUE(bytes[0] == bytes[2]) << in << ": outputs differ between 1 thread and the default";
  }
}

TEST(GltfCli, ThreadsOptionIsChecked) {
  const fs::path dir = temp_dir("cli_threads");
  write_file(dir / "disc.glb", make_disc_glb());
  for (const char* bad : {"-1", "x", "257", "2.5", ""}) {
    const CliRun r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "o.glb").string() + " --threads '" +
                                    bad + "'",
                                dir);
    EXPECT_EQ(r.rc, 2) << bad;
    EXPECT_NE(r.err.find("--threads"), std::string::npos) << r.err;
  }
}

TEST(GltfCli, GltfOutWritesBinAndCopiesImages) {
  const fs::path dir = temp_dir("cli_gltf");
  const fs::path src = sample("CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf");
  ASSERT_TRUE(fs::exists(src)) << src << " missing (the test corpus)";
  const CliRun r = run_unfold(src.string() + " -o " + (dir / "truck.gltf").string(), dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "truck.bin"));
  EXPECT_TRUE(fs::exists(dir / "CesiumMilkTruck.png"));
  EXPECT_NE(read_file(dir / "truck.gltf").find("KHR_draco_mesh_compression"), std::string::npos);
  // --no-draco, --embed: one file, no Draco.
  const CliRun e = run_unfold(src.string() + " -o " + (dir / "embedded.gltf").string() +
                               " --embed --no-draco",
                           dir);
  ASSERT_EQ(e.rc, 0) << e.err;
  const std::string text = read_file(dir / "embedded.gltf");
  EXPECT_EQ(text.find("KHR_draco_mesh_compression"), std::string::npos);
  EXPECT_NE(text.find("data:image/png;base64,"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "embedded.bin"));
}

TEST(GltfCli, DracoOnRequest) {
  const fs::path dir = temp_dir("cli_draco");
  DiscOptions no_morph;
  no_morph.morph_target = false;  // primitives with morph targets stay uncompressed
  write_file(dir / "disc.glb", make_disc_glb(no_morph));
  const CliRun r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "out.glb").string() + " --draco", dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(read_file(dir / "out.glb").find("KHR_draco_mesh_compression"), std::string::npos);
}

TEST(GltfCli, OverwriteOption) {
  const fs::path dir = temp_dir("cli_overwrite");
  write_file(dir / "disc.glb", make_disc_glb());
  CliRun r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "out.glb").string() +
                         " --options '{\"overwrite\": true}'",
                     dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(Json::parse(r.out)["meshes"][0]["primitives"][0]["texcoord"], 0);
  r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "out.glb").string() +
                     " --options '{\"overwrite\": 1}'",
                 dir);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("options.overwrite"), std::string::npos) << r.err;
}

// --bake / "bake": true (needs overwrite): the textures follow the new UVs; the .gltf output
// gets the baked PNG in its .bin, validator clean.
TEST(GltfCli, BakeOption) {
  const fs::path dir = temp_dir("cli_bake");
  const std::string box = sample("BoxTextured/glTF-Binary/BoxTextured.glb").string();
  CliRun r = run_unfold(box + " -o " + (dir / "out.glb").string() + " --bake", dir);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--bake: needs \"overwrite\": true"), std::string::npos) << r.err;
  r = run_unfold(box + " -o " + (dir / "out.glb").string() + " --options '{\"bake\": true}'", dir);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("options.bake"), std::string::npos) << r.err;
  r = run_unfold(
      box + " -o " + (dir / "out.glb").string() + " --options '{\"bake\": 1, \"overwrite\": true}'",
      dir);
  EXPECT_EQ(r.rc, 2);
  r = run_unfold(
      corpus::path("disk/cat_head.obj").string() + " -o " + (dir / "out.obj").string() + " --bake",
      dir);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--bake"), std::string::npos) << r.err;
  r = run_unfold(
      box + " -o " + (dir / "out.gltf").string() +
          " --bake --options '{\"overwrite\": true, \"packing\": {\"resolution\": 256}}'",
      dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  const Json stats = Json::parse(r.out);
  EXPECT_EQ(stats["baked_textures"], 1);
  EXPECT_EQ(stats["bake_resolution"], 256);
  EXPECT_EQ(stats["bake"]["dropped_images"], 1);
  StatusOr<Asset> back = read_asset((dir / "out.gltf").string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->impl().model.images.size(), 1u);
  EXPECT_EQ(back->impl().model.images[0].mimeType, "image/png");
  UNFOLD_REQUIRE_NODE_TOOLS();
  const Json v = validate(dir / "out.gltf");
  EXPECT_EQ(v.value("errors", -1), 0) << v.dump();
  EXPECT_EQ(v.value("warnings", -1), 0) << v.dump();
}

TEST(GltfCli, UsageAndBadFiles) {
  const fs::path dir = temp_dir("cli_bad");
  const std::string glb = make_disc_glb();
  write_file(dir / "disc.glb", glb);
  write_file(dir / "truncated.glb", glb.substr(0, glb.size() / 2));
  CliRun r = run_unfold((dir / "truncated.glb").string() + " -o " + (dir / "out.glb").string(), dir);
  EXPECT_EQ(r.rc, 3);
  EXPECT_NE(r.err.find("truncated.glb"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("GLB"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
  r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "out.obj").string(), dir);
  EXPECT_EQ(r.rc, 2) << r.err;
  r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "out.glb").string() + " --embed", dir);
  EXPECT_EQ(r.rc, 2) << r.err;
  r = run_unfold((dir / "disc.glb").string() + " -o " + (dir / "out.glb").string() +
                     " --draco --no-draco",
                 dir);
  EXPECT_EQ(r.rc, 2) << r.err;
  const std::string obj = corpus::path("disk/cat_head.obj").string();
  r = run_unfold(obj + " -o " + (dir / "out.obj").string() + " --draco", dir);
  EXPECT_EQ(r.rc, 2) << r.err;
  r = run_unfold(obj + " -o " + (dir / "out.glb").string() + " --embed", dir);
  EXPECT_EQ(r.rc, 2) << r.err;
  r = run_unfold((dir / "missing.glb").string() + " -o " + (dir / "out.glb").string(), dir);
  EXPECT_EQ(r.rc, 3) << r.err;
}

// An OBJ / OFF / PLY input written as glTF (gltf::mesh_asset through write_asset): a disc (its
// UVs fitted into [0,1]^2) and an atlas, as .glb, Draco .glb and an embedded .gltf; each one
// validator clean, TEXCOORD_0 in [0,1] on every vertex of the one primitive (Draco's grid has 0 and
// 1 on it: 2^-16 outside before), and the stats the
// CLI printed those of the file (no flipped or overlapping face read back).
TEST(GltfCli, MeshInputWrittenAsGltf) {
  UNFOLD_REQUIRE_NODE_TOOLS();
  const fs::path dir = temp_dir("gltf_cli_mesh_input");
  const std::vector<std::string> inputs = {corpus::path("disk/cat_head.obj").string(),
                                           corpus::path("closed/icosphere.obj").string()};
  for (const std::string& input : inputs) {
    for (const std::string& out : {std::string("out.glb"), std::string("out_draco.glb"),
                                   std::string("out.gltf")}) {
      const fs::path path = dir / out;
      const std::string flags = out == "out_draco.glb" ? " --draco"
                                : out == "out.gltf"     ? " --embed"
                                                        : "";
      const fs::path stats_path = dir / "stats.json";
      CliRun r = run_unfold(input + " -o " + path.string() + flags + " --stats " +
                                stats_path.string(),
                            dir);
      ASSERT_EQ(r.rc, 0) << input << " -> " << out << ": " << r.err;
      const Json stats = Json::parse(read_file(stats_path));
      EXPECT_EQ(stats.value("flipped_faces", -1), 0) << input << " -> " << out;
      EXPECT_EQ(stats.value("overlapping_faces", -1), 0) << input << " -> " << out;
      if (out == "out_draco.glb") {
        EXPECT_GE(stats.value("draco_texcoord_bits", 0), 14) << input;
      }
      StatusOr<Asset> asset = read_asset(path.string());
      ASSERT_TRUE(asset.ok()) << asset.status().message();
      EXPECT_EQ(asset->num_meshes(), 1);
      EXPECT_EQ(asset->had_draco(), out == "out_draco.glb");
      StatusOr<std::vector<StoredLayout>> layouts = stored_layouts(*asset);
      ASSERT_TRUE(layouts.ok()) << layouts.status().message();
      ASSERT_EQ(layouts->size(), 1u) << input << " -> " << out;
      const LayoutDefects d = measure_layout_defects((*layouts)[0].mesh_data, (*layouts)[0].uv);
      EXPECT_EQ(d.flipped_faces, 0) << input << " -> " << out;
      EXPECT_EQ(d.overlapping_faces, 0) << input << " -> " << out;
      for (const Vec2d& t : (*layouts)[0].uv) {
        // (Draco dequantizes in float: the square's side may come back one ulp outside.)
        constexpr double kUlp = 0x1p-23;
        ASSERT_TRUE(t[0] >= -kUlp && t[0] <= 1 + kUlp && t[1] >= -kUlp && t[1] <= 1 + kUlp)
            << input << " -> " << out << ": " << t[0] << " " << t[1];
      }
      const Json report = validate(path);
      EXPECT_EQ(report.value("errors", -1), 0) << input << " -> " << out << ": " << report.dump();
    }
  }
}

}  // namespace
}  // namespace unfold::gltf::test
