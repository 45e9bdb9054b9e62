// `unfold` on voxel input (.vox / .vol), as a child process: textured GLB out (validated),
// OBJ out, closed objects through the atlas, broken files (exit 3).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <set>
#include <sys/wait.h>

#include "../corpus.h"
#include "digital_test_util.h"
#include "gltf_test_util.h"
#include "unfold/voxel/surfel_gltf.h"
#include "vox_test_files.h"

namespace unfold::voxel {
namespace {

namespace fs = std::filesystem;
using gltf::test::Json;

struct CliRun {
  int rc = 0;
  std::string out;  // stdout + stderr
};

CliRun unfold_cli(const std::string& args) {
  CliRun r;
  r.out = gltf::test::run_capture(std::string(UNFOLD_BIN_DIR) + "/unfold " + args + " 2>&1", &r.rc);
  if (WIFEXITED(r.rc)) r.rc = WEXITSTATUS(r.rc);
  return r;
}

// A half ball of radius r standing on the grid floor (z = 0), voxels coloured by height.
digital::VoxelVolume dome(double r) {
  const double c = std::floor(r + 2);
  digital::VoxelVolume v = digital::testing::digitised_ball(r, {c + 0.31, c + 0.17, 0.0}, true);
  for (int z = 0; z < v.size[2]; ++z)
    for (int y = 0; y < v.size[1]; ++y)
      for (int x = 0; x < v.size[0]; ++x)
        if (v.filled(x, y, z)) v.values[v.index(x, y, z)] = static_cast<std::uint8_t>(1 + z / 3);
  return v;
}

Json stats_of(const std::string& out) {
  const std::size_t brace = out.find('{');
  return brace == std::string::npos ? Json() : Json::parse(out.substr(brace), nullptr, false);
}

TEST(VoxelCli, OpenDomeVoxToTexturedGlb) {
  const fs::path dir = gltf::test::temp_dir("voxel_cli");
  gltf::test::write_file(dir / "dome.vox", vox_of_volume(dome(9), true));
  const CliRun r = unfold_cli((dir / "dome.vox").string() + " -o " + (dir / "dome.glb").string() + " --open-floor");
  ASSERT_EQ(r.rc, 0) << r.out;
  const Json stats = stats_of(r.out);
  ASSERT_TRUE(stats.is_object()) << r.out;
  EXPECT_EQ(stats["structure"], "digital");
  EXPECT_EQ(stats["flipped_faces"], 0);
  EXPECT_EQ(stats["overlapping_faces"], 0);
  // The texture is in the GLB and holds the palette colours of the voxels (at least 3 bands).
  const std::string glb = gltf::test::read_file(dir / "dome.glb");
  std::uint32_t jlen = 0;
  std::memcpy(&jlen, glb.data() + 12, 4);
  const Json doc = Json::parse(glb.substr(20, jlen));
  ASSERT_EQ(doc["images"].size(), 1u);
  EXPECT_EQ(doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
  const Json& view = doc["bufferViews"][doc["images"][0]["bufferView"].get<int>()];
  const std::string bin = glb.substr(20 + jlen + 8);
  auto img = decode_png(bin.substr(view["byteOffset"].get<std::size_t>(), view["byteLength"].get<std::size_t>()));
  ASSERT_TRUE(img.ok());
  std::set<std::array<int, 3>> seen;
  for (std::size_t k = 0; k + 3 < img->rgba.size(); k += 4)
    if (img->rgba[k + 3] == 255) seen.insert({img->rgba[k], img->rgba[k + 1], img->rgba[k + 2]});
  // The test palette: RGBA entry k (the colour of index k + 1) is (40 (k % 6), 255 - 30 (k % 8), k);
  // the bands (indices 1..3: z = 0..8 for r = 9) all show up, and nothing else.
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(seen.count({40 * (k % 6), 255 - 30 * (k % 8), k})) << "band " << k + 1;
  EXPECT_EQ(seen.size(), 3u);
  UNFOLD_REQUIRE_NODE_TOOLS();
  const Json report = gltf::test::validate(dir / "dome.glb");
  EXPECT_EQ(report["errors"], 0) << report.dump();
}

TEST(VoxelCli, OpenDomeVolToObj) {
  const fs::path dir = gltf::test::temp_dir("voxel_cli_vol");
  gltf::test::write_file(dir / "dome.vol", vol_file(dome(6)));
  const CliRun r = unfold_cli((dir / "dome.vol").string() + " -o " + (dir / "dome.obj").string() +
                           " --open-floor --options '{\"preset\": \"authalic\"}'");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(stats_of(r.out)["structure"], "digital");
  const std::string obj = gltf::test::read_file(dir / "dome.obj");
  EXPECT_NE(obj.find("\nvt "), std::string::npos);
  // An explicit structure wins over the detection.
  const CliRun q = unfold_cli((dir / "dome.vol").string() + " -o " + (dir / "q.obj").string() +
                           " --open-floor --options '{\"structure\": \"quad\"}'");
  ASSERT_EQ(q.rc, 0) << q.out;
  EXPECT_EQ(stats_of(q.out)["structure"], "quad");
}

// A closed object goes through the atlas (voxel_atlas_test checks the GLBs): here the OBJ
// output, one vt per chart corner, and an explicit structure that still wins.
TEST(VoxelCli, ClosedDomeToObjThroughTheAtlas) {
  const fs::path dir = gltf::test::temp_dir("voxel_cli_closed");
  gltf::test::write_file(dir / "dome.vol", vol_file(dome(5)));
  const CliRun r = unfold_cli((dir / "dome.vol").string() + " -o " + (dir / "dome.obj").string());
  ASSERT_EQ(r.rc, 0) << r.out;
  const Json stats = stats_of(r.out);
  EXPECT_EQ(stats["structure"], "digital");
  EXPECT_GE(stats["charts"].get<int>(), 2);  // a sphere needs at least two discs
  EXPECT_EQ(stats["flipped_faces"], 0);
  const std::string obj = gltf::test::read_file(dir / "dome.obj");
  std::size_t v = 0, vt = 0;
  for (std::size_t at = obj.find('\n'); at != std::string::npos; at = obj.find('\n', at + 1)) {
    v += obj.compare(at + 1, 2, "v ") == 0;
    vt += obj.compare(at + 1, 3, "vt ") == 0;
  }
  EXPECT_GT(vt, v);  // split at the seams
  const CliRun q = unfold_cli((dir / "dome.vol").string() + " -o " + (dir / "q.obj").string() +
                              " --options '{\"structure\": \"quad\"}'");
  ASSERT_EQ(q.rc, 0) << q.out;
  EXPECT_EQ(stats_of(q.out)["structure"], "quad");
}

TEST(VoxelCli, BadFilesExit3) {
  const fs::path dir = gltf::test::temp_dir("voxel_cli_bad");
  gltf::test::write_file(dir / "cut.vox", vox_of_volume(dome(4), false).substr(0, 40));
  const CliRun cut = unfold_cli((dir / "cut.vox").string() + " -o " + (dir / "c.glb").string());
  EXPECT_EQ(cut.rc, 3) << cut.out;
  EXPECT_NE(cut.out.find("vox:"), std::string::npos) << cut.out;
  gltf::test::write_file(dir / "cut.vol", "X: 4\nY: 4\n");
  const CliRun vol = unfold_cli((dir / "cut.vol").string() + " -o " + (dir / "c.glb").string());
  EXPECT_EQ(vol.rc, 3) << vol.out;
  const CliRun ext = unfold_cli(corpus::path("voxel/gate.vox").string() + " -o " + (dir / "k.off").string());
  EXPECT_EQ(ext.rc, 2) << ext.out;
  const CliRun flag = unfold_cli(corpus::path("quad/cube.off").string() + " -o " + (dir / "c.obj").string() + " --open-floor");
  EXPECT_EQ(flag.rc, 2) << flag.out;
}

}  // namespace
}  // namespace unfold::voxel
