// Flips and overlaps counted on the files the tool writes (issue 20, item 1): the CLI runs on
// every corpus mesh of the atlas folders (closed/, multi_component/, boundary_multi/, quad/,
// bad/), every voxel model and every glTF sample, writes .obj and .ply (meshes, voxels; meshes
// also .glb with Draco) or .glb without and with Draco (glTF), and the file is read back as a reader would (written_layout.h: OBJ vt, PLY float,
// glTF float or Draco-decoded TEXCOORD) and measured with measure_layout_defects. Every file
// must have no flipped and no overlapping face, and the stats the CLI printed must be those of
// the file. Sanitizer builds take the small files of tests/data only (a few seconds).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "corpus.h"
#include "written_layout.h"

namespace unfold {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::string input;  // corpus-relative
  std::string output_extension;
  std::string flags;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.input << " -> " << c.output_extension << " " << c.flags; }

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string n = info.param.input + info.param.output_extension + info.param.flags;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

std::vector<Case> cases() {
  std::vector<Case> out;
#ifdef UNFOLD_SANITIZE_BUILD
  constexpr std::uintmax_t kMaxBytes = 40000;  // a few seconds under the sanitizers
#else
  // All but kitten_hires (3.8 MB, 106k faces: 25 s a file; the atlas suite covers it).
  constexpr std::uintmax_t kMaxBytes = 1 << 20;
#endif
  auto small_enough = [&](const std::string& rel) {
    std::error_code ec;
#ifdef UNFOLD_SANITIZE_BUILD
    if (!corpus::in_repo(rel)) return false;
#endif
    return fs::file_size(corpus::path(rel), ec) <= kMaxBytes && !ec;
  };
  for (const char* folder : {"closed", "multi_component", "boundary_multi", "quad", "bad"})
    for (const std::string& f : corpus::files(folder, corpus::mesh_extensions())) {
      const std::string rel = std::string(folder) + "/" + f;
      if (!small_enough(rel)) continue;
      for (const char* ext : {".obj", ".ply"}) out.push_back({rel, ext, ""});
      // gltf::mesh_asset, Draco-quantized UVs. Not moebius.obj: on a non-orientable surface
      // "mirrored relative to its surface neighbours" has no one answer across the cut, and the
      // count follows the face order, which Draco's encoder changes (its file holds the plain
      // GLB's triangles with the same windings and UV signs; the plain GLB and OBJ read 0).
      if (f != "moebius.obj") out.push_back({rel, ".glb", "--draco"});
    }
  for (const std::string& f : corpus::files("voxel", {".vox", ".vol"})) {
    const std::string rel = "voxel/" + f;
    // teapot.vox (115 kB, 56k faces) takes a minute a file; vase.vox of tests/data is kept.
    if (!small_enough(rel) || f == "teapot.vox") continue;
    for (const char* ext : {".obj", ".ply"}) out.push_back({rel, ext, ""});
  }
  for (const std::string& f : corpus::files("gltf", {".glb", ".gltf"}, true)) {
    const std::string rel = "gltf/" + f;
    if (!small_enough(rel)) continue;
    for (const char* flags : {"--no-draco", "--draco"}) out.push_back({rel, ".glb", flags});
  }
  return out;
}

class WrittenFiles : public ::testing::TestWithParam<Case> {};

TEST_P(WrittenFiles, HaveNoFlipsOrOverlapsAndTheStatsSaySo) {
  const Case& c = GetParam();
  const fs::path dir = fs::path(::testing::TempDir()) / ("written_files_" + case_name({c, 0}));
  fs::create_directories(dir);
  const fs::path out = dir / ("out" + c.output_extension), stats = dir / "stats.json";
  const std::string cmd = std::string(UNFOLD_BIN_DIR "/unfold '") + corpus::path(c.input).string() + "' -o '" +
                          out.string() + "' -q --threads 1 " + c.flags + " --stats '" + stats.string() + "' 2>'" +
                          (dir / "err").string() + "'";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    // Inputs the tool refuses (no usable face) write nothing: nothing to measure.
    std::ifstream err(dir / "err");
    const std::string message((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
    ASSERT_NE(message.find("invalid_mesh"), std::string::npos) << cmd << ": " << message;
    return;
  }
  StatusOr<std::vector<atlas_test::WrittenLayout>> layouts = atlas_test::read_written_layouts(out.string());
  ASSERT_TRUE(layouts.ok()) << layouts.status().ToString();
  std::ifstream in(stats);
  const nlohmann::json s = nlohmann::json::parse(in);
  int flipped = 0, overlapping = 0;
  for (const auto& l : *layouts) {
    const LayoutDefects d = measure_layout_defects(l.mesh, l.uv);
    EXPECT_EQ(d.flipped_faces, 0) << l.name;
    EXPECT_EQ(d.overlapping_faces, 0) << l.name;
    EXPECT_EQ(d.mirrored_island_faces, 0) << l.name;
    flipped += d.flipped_faces;
    overlapping += d.overlapping_faces;
  }
  EXPECT_EQ(s.at("flipped_faces").get<int>(), flipped);
  EXPECT_EQ(s.at("overlapping_faces").get<int>(), overlapping);
}

INSTANTIATE_TEST_SUITE_P(Corpus, WrittenFiles, ::testing::ValuesIn(cases()), case_name);

}  // namespace
}  // namespace unfold
