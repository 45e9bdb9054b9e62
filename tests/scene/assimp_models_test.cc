// Debian's assimp-testmodels (/usr/share/assimp/models: the assimp project's own test files)
// through the `unfold` CLI, one test per folder: every file whose extension Unfold routes to
// assimp either becomes a glb that the Khronos validator passes with every triangle primitive
// parameterized and no flipped or overlapping triangle in the stats, or is refused with a message
// and exit 3 (a bad mesh); the CLI never dies by a signal or any other exit code. Files in
// invalid/ (and its native OBJ / OFF / PLY ones) must be refused. Skipped when the package is not
// installed (scripts/install-deps.sh installs it); files above max_bytes() or max_triangles() are
// skipped to bound the suite (smaller bounds under UNFOLD_SMALL_TESTS); scripts/assimp_sweep.py
// runs them all for docs/formats.md.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "unfold/scene/assimp_formats.h"
#include "unfold/scene/scene_message.h"

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const fs::path kModels = "/usr/share/assimp/models";
const std::string kUnfold = std::string(UNFOLD_BIN_DIR) + "/unfold";

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string run(const std::string& command, int* status) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) {
    *status = -1;
    return out;
  }
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  *status = pclose(p);
  return out;
}

bool small_tests() {
  const char* v = std::getenv("UNFOLD_SMALL_TESTS");
  return v != nullptr && std::string(v) == "1";
}
// 232 of the 301 routed files are at most 128 KB (Debian 12's package); the larger ones take
// most of the time (scripts/assimp_sweep.py: all of them, about 6 min on 2 busy cores).
std::uintmax_t max_bytes() { return small_tests() ? 16'000 : 128'000; }
// Small files can still make large meshes (AC and Blender subdivision surfaces, NFF spheres):
// files whose decoded scene has more triangles are skipped too (sample_subdiv.ac, 2.8 KB, took
// 39 s; the slowest kept file takes about 2 s).
std::size_t max_triangles() { return small_tests() ? 2'000 : 20'000; }

// The decoded scene's triangle count (unfold-decode alone), or 0 when it does not decode.
std::size_t decoded_triangles(const fs::path& file) {
  int status = 0;
  const std::string message = run(quote(std::string(UNFOLD_BIN_DIR) + "/unfold-decode") + " " +
                                      quote(file.extension().string().substr(1)) + " < " +
                                      quote(file.string()) + " 2>/dev/null",
                                  &status);
  unfold::StatusOr<unfold::scene::Scene> scene = unfold::scene::decode_scene_message(message);
  return scene.ok() ? scene->num_triangles() : 0;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool routed(const fs::path& p) {
  return unfold::scene::assimp_format_for_path(p.string()) != nullptr;
}
bool native_mesh(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".obj" || e == ".off" || e == ".ply" || e == ".stl";
}

std::vector<std::string> folders() {
  std::vector<std::string> out;
  std::error_code ec;
  if (!fs::is_directory(kModels, ec)) return {"absent"};
  for (const auto& e : fs::directory_iterator(kModels)) {
    if (e.is_directory()) out.push_back(e.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

class AssimpModels : public ::testing::TestWithParam<std::string> {};

TEST_P(AssimpModels, ConvertOrRefuseClearly) {
  if (GetParam() == "absent")
    GTEST_SKIP() << kModels << " is absent (apt-get install assimp-testmodels)";
  const std::string node_modules = UNFOLD_NODE_MODULES;
  if (!fs::exists(node_modules + "/gltf-validator")) {
    if (std::getenv("CI") != nullptr) FAIL() << "no gltf-validator in " << node_modules;
    GTEST_SKIP() << "no gltf-validator in " << node_modules << " (scripts/install-node-tools.sh)";
  }
  const bool invalid = GetParam() == "invalid";
  std::vector<fs::path> files;
  int skipped = 0;
  for (const auto& e : fs::recursive_directory_iterator(kModels / GetParam())) {
    if (!e.is_regular_file() || !(routed(e.path()) || (invalid && native_mesh(e.path())))) continue;
    if (e.file_size() > max_bytes() ||
        (routed(e.path()) && decoded_triangles(e.path()) > max_triangles())) {
      ++skipped;
      continue;
    }
    files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty())
    GTEST_SKIP() << "no routed file of at most " << max_bytes() << " bytes (" << skipped
                 << " larger)";

  const fs::path out_dir = fs::path(UNFOLD_BIN_DIR) / "assimp_models_test_out" / GetParam();
  fs::create_directories(out_dir);
  std::vector<std::string> written;            // glb files to validate
  std::map<std::string, std::string> name_of;  // glb -> model
  int converted = 0, refused = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string rel = fs::relative(files[i], kModels).string();
    const fs::path glb = out_dir / ("out" + std::to_string(i) + ".glb");
    fs::remove(glb);
    const fs::path err = out_dir / ("err" + std::to_string(i) + ".txt");
    int status = 0;
    const std::string stats_text =
        run(quote(kUnfold) + " " + quote(files[i].string()) + " -o " + quote(glb.string()) +
                " --quiet 2>" + quote(err.string()),
            &status);
    ASSERT_TRUE(WIFEXITED(status))
        << rel << ": the CLI did not exit normally (status " << status << ")";
    const int code = WEXITSTATUS(status);
    const std::string stderr_text = slurp(err);
    ASSERT_TRUE(code == 0 || code == 3) << rel << ": exit " << code << ": " << stderr_text;
    if (code == 3) {
      ++refused;
      EXPECT_EQ(stderr_text.rfind("unfold: ", 0), 0u) << rel << ": " << stderr_text;
      EXPECT_GT(stderr_text.size(), 20u) << rel;
      continue;
    }
    EXPECT_FALSE(invalid) << rel << " in invalid/ was converted";
    ++converted;
    const Json stats = Json::parse(stats_text, nullptr, false);
    ASSERT_FALSE(stats.is_discarded()) << rel << ": stats are not JSON";
    EXPECT_EQ(stats["asset"]["parameterized_primitives"], stats["asset"]["primitives"]) << rel;
    ASSERT_TRUE(stats.contains("converted")) << rel;
    EXPECT_TRUE(stats["converted"]["dropped"].is_object()) << rel;
    // Every converted file without flips or overlaps (Collada/Cinema4D.dae, whose one-chart
    // disc layouts collapsed, becomes an atlas: unwrap_mesh.h).
    EXPECT_EQ(stats.value("flipped_faces", -1), 0) << rel;
    EXPECT_EQ(stats.value("overlapping_faces", -1), 0) << rel;
    written.push_back(glb.string());
    name_of[glb.string()] = rel;
  }
  if (!written.empty()) {
    std::string command = "node " +
                          quote(std::string(UNFOLD_SOURCE_DIR) + "/tests/scene/validate_many.js") +
                          " " + quote(node_modules + "/gltf-validator");
    for (const auto& w : written) command += " " + quote(w);
    int status = 0;
    std::istringstream lines(run(command + " 2>&1", &status));
    std::string line;
    std::size_t reports = 0;
    while (std::getline(lines, line)) {
      const Json r = Json::parse(line, nullptr, false);
      ASSERT_FALSE(r.is_discarded()) << "validator: " << line;
      ++reports;
      EXPECT_EQ(r["errors"], 0) << name_of[r["file"].get<std::string>()] << ": "
                                << r["codes"].dump();
    }
    EXPECT_EQ(reports, written.size());
  }
  std::printf("%s: %d converted, %d refused, %d skipped (over %ju bytes or %zu triangles)\n",
              GetParam().c_str(), converted, refused, skipped, max_bytes(), max_triangles());
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return s;
}

INSTANTIATE_TEST_SUITE_P(Folders, AssimpModels, ::testing::ValuesIn(folders()), test_name);

}  // namespace
