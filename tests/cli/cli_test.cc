// Runs the built `unfold` binary (UNFOLD_BIN_DIR/unfold) as a child process and checks exit codes,
// messages and outputs. Children are started with posix_spawn (no shell), so a crash shows up as a
// signal in the wait status rather than as a shell's 128+N exit code.
//
// Suites: CliUsage / CliInput need only argument, option and input handling. CliSolve and
// CliBadMeshes need the real solver (they fail with exit 3 "solver not implemented yet" until it
// lands). UNFOLD_SMALL_TESTS=1 skips meshes above 20k faces (sanitizer CI).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../corpus.h"

namespace corpus = unfold::corpus;

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kUnfold = UNFOLD_BIN_DIR "/unfold";
const std::string kCatHead = corpus::path("disk/cat_head.obj").string();
const std::string kClosed = corpus::path("closed/icosphere.obj").string();
constexpr int kRunTimeoutS = 540;  // below ctest's 600 s per test
constexpr long kSmallTestMaxFaces = 20000;

const std::set<std::string> kStatsKeys = {"faces",
                                          "vertices",
                                          "angle_error_mean_rad",
                                          "angle_error_max_rad",
                                          "area_ratio_mean",
                                          "length_ratio_mean",
                                          "stretch_l2",
                                          "stretch_linf",
                                          "qc_mean",
                                          "qc_p95",
                                          "flipped_faces",
                                          "overlapping_faces",
                                          "iterations",
                                          "termination",
                                          "energy",
                                          "time_ms",
                                          "algorithm",
                                          "initialization",
                                          "structure",
                                          "unknowns",
                                          "notes"};
const std::set<std::string> kEnergyKeys = {
    "conformal", "circle", "boundary_length", "edge_length", "area", "boundary_angle", "total"};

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

bool small_tests() {
  const char* v = std::getenv("UNFOLD_SMALL_TESTS");
  return v != nullptr && std::string(v) == "1";
}

struct RunResult {
  int status = -1;  // waitpid status
  bool timed_out = false;
  std::string out, err;

  bool exited() const { return !timed_out && WIFEXITED(status); }
  int code() const { return exited() ? WEXITSTATUS(status) : -1; }
  std::string describe() const {
    std::ostringstream s;
    if (timed_out) {
      s << "timed out after " << kRunTimeoutS << " s";
    } else if (WIFEXITED(status)) {
      s << "exit " << WEXITSTATUS(status);
    } else if (WIFSIGNALED(status)) {
      s << "killed by signal " << WTERMSIG(status) << " (" << strsignal(WTERMSIG(status)) << ")";
    } else {
      s << "wait status " << status;
    }
    s << "\n--- stderr ---\n" << err.substr(0, 4000) << "\n--- stdout ---\n" << out.substr(0, 2000);
    return s.str();
  }
};

// Runs `unfold args...` with stdin from /dev/null and stdout/stderr captured through files in
// `dir`.
RunResult run_unfold(const std::vector<std::string>& args, const fs::path& dir) {
  static int counter = 0;
  const int n = counter++;
  const std::string out_path = (dir / ("stdout." + std::to_string(n))).string();
  const std::string err_path = (dir / ("stderr." + std::to_string(n))).string();

  std::vector<std::string> argv_strings = {kUnfold};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, kUnfold.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  RunResult r;
  if (rc != 0) {
    r.err = std::string("posix_spawn failed: ") + std::strerror(rc);
    return r;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kRunTimeoutS);
  for (;;) {
    const pid_t w = waitpid(pid, &r.status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &r.status, 0);
      r.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  r.out = read_file(out_path);
  r.err = read_file(err_path);
  fs::remove(out_path);
  fs::remove(err_path);
  return r;
}

// Face count read cheaply from the file (OBJ `f` lines, OFF / PLY headers); -1 when unknown.
long count_faces(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  std::ifstream in(path, std::ios::binary);
  if (ext == ".obj") {
    long faces = 0;
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream s(line);
      std::string keyword;
      s >> keyword;
      if (keyword == "f" || keyword == "fo") ++faces;
    }
    return faces;
  }
  if (ext == ".off") {
    std::string token;
    std::vector<long> counts;
    while (counts.size() < 2 && in >> token) {
      if (token[0] == '#') {
        std::string rest;
        std::getline(in, rest);
        continue;
      }
      if (token.find("OFF") != std::string::npos) continue;
      counts.push_back(std::strtol(token.c_str(), nullptr, 10));
    }
    return counts.size() == 2 ? counts[1] : -1;
  }
  if (ext == ".ply") {
    std::string line;
    while (std::getline(in, line) && line.rfind("end_header", 0) != 0) {
      std::istringstream s(line);
      std::string element, name;
      long n = -1;
      if (s >> element >> name >> n && element == "element" && name == "face") return n;
    }
  }
  return -1;
}

// All whitespace-separated statements of an OBJ with the given keyword.
std::vector<std::vector<std::string>> obj_statements(const std::string& text,
                                                     const std::string& keyword) {
  std::vector<std::vector<std::string>> result;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string k;
    if (!(s >> k) || k != keyword) continue;
    std::vector<std::string> tokens;
    for (std::string t; s >> t;) tokens.push_back(t);
    result.push_back(tokens);
  }
  return result;
}

// Checks the `f v/vt[/vn]` form with vt == v for every corner; returns "" or the first problem.
std::string check_face_corners(const std::string& obj_text, bool want_normals) {
  for (const auto& face : obj_statements(obj_text, "f")) {
    if (face.size() < 3) return "face with fewer than 3 corners";
    for (const std::string& corner : face) {
      const std::size_t a = corner.find('/');
      if (a == std::string::npos) return "corner without /vt: " + corner;
      const std::size_t b = corner.find('/', a + 1);
      const std::string v = corner.substr(0, a);
      const std::string vt =
          corner.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
      if (v.empty() || vt.empty() || v != vt) return "corner v/vt mismatch: " + corner;
      if (v.find_first_not_of("0123456789") != std::string::npos) return "bad index: " + corner;
      if (want_normals && (b == std::string::npos || b + 1 >= corner.size())) {
        return "corner lost its normal: " + corner;
      }
    }
  }
  return "";
}

std::set<std::string> keys_of(const Json& j) {
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  return keys;
}

// "" or what is wrong with a stats document.
std::string check_stats(const std::string& text) {
  const Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded()) return "stats are not valid JSON: " + text.substr(0, 500);
  if (!j.is_object()) return "stats are not a JSON object";
  // An atlas (any surface that is not a disc) adds its own keys to the core's.
  std::set<std::string> expected = kStatsKeys;
  if (j.contains("charts")) {
    expected.insert({"charts", "seam_length_ratio", "packing_efficiency", "texel_density_spread",
                     "repairs", "chart_stats", "input_inconsistent_winding_faces",
                     "quantization_fixes"});
  }
  if (keys_of(j) != expected) return "stats keys differ: " + j.dump();
  if (!j["energy"].is_object() || keys_of(j["energy"]) != kEnergyKeys) {
    return "energy keys differ: " + j["energy"].dump();
  }
  if (!j["time_ms"].is_object() || !j["time_ms"].contains("total")) return "time_ms.total missing";
  if (!j["notes"].is_array()) return "notes is not an array";
  if (!j["termination"].is_string()) return "termination is not a string";
  return "";
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}
bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "unfold_cli_test_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
    dir_ = tmpl;
  }
  void TearDown() override {
    if (HasFailure() && std::getenv("UNFOLD_KEEP_TEST_FILES") != nullptr) {
      std::fprintf(stderr, "test files kept in %s\n", dir_.c_str());
      return;
    }
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  RunResult run(const std::vector<std::string>& args) { return run_unfold(args, dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Usage / options failure: exit 2 and a message starting with "unfold: " naming `mention`.
  void expect_usage_error(const std::vector<std::string>& args, const std::string& mention) {
    const RunResult r = run(args);
    EXPECT_EQ(r.code(), 2) << r.describe();
    EXPECT_TRUE(starts_with(r.err, "unfold: ")) << r.describe();
    EXPECT_TRUE(contains(r.err, mention)) << "stderr should mention '" << mention << "'\n"
                                          << r.describe();
    EXPECT_TRUE(r.out.empty()) << r.describe();
  }

  fs::path dir_;
};

// ---------------------------------------------------------------- usage and options (exit 2)

class CliUsage : public CliTest {};

TEST_F(CliUsage, NoArguments) { expect_usage_error({}, "usage: unfold INPUT -o OUTPUT"); }

TEST_F(CliUsage, Help) {
  for (const char* flag : {"--help", "-h"}) {
    const RunResult r = run({flag});
    EXPECT_EQ(r.code(), 0) << r.describe();
    EXPECT_TRUE(contains(r.out, "Usage: unfold INPUT -o OUTPUT")) << r.out;
    EXPECT_TRUE(contains(r.out, "--options")) << r.out;
    EXPECT_TRUE(r.err.empty()) << r.err;
  }
  // --help wins over other (even bad) arguments.
  EXPECT_EQ(run({"--bogus", "--help"}).code(), 0);
}

TEST_F(CliUsage, Version) {
  const RunResult r = run({"--version"});
  EXPECT_EQ(r.code(), 0) << r.describe();
  EXPECT_TRUE(starts_with(r.out, "unfold ")) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST_F(CliUsage, MissingOutput) { expect_usage_error({kCatHead}, "-o"); }

TEST_F(CliUsage, MissingInput) { expect_usage_error({"-o", path("out.obj")}, "INPUT"); }

TEST_F(CliUsage, OptionWithoutValue) {
  expect_usage_error({kCatHead, "-o"}, "'-o'");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options"}, "'--options'");
}

TEST_F(CliUsage, UnknownFlag) {
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--frobnicate"}, "--frobnicate");
}

TEST_F(CliUsage, TwoInputs) {
  expect_usage_error({kCatHead, kCatHead, "-o", path("out.obj")}, "only one INPUT");
}

TEST_F(CliUsage, RepeatedOption) {
  expect_usage_error({kCatHead, "-o", path("a.obj"), "--output", path("b.obj")}, "more than once");
}

TEST_F(CliUsage, UnknownOutputExtension) {
  for (const char* name : {"out.xyz", "out", "out.stl"}) {
    expect_usage_error({kCatHead, "-o", path(name)}, name);
    EXPECT_FALSE(fs::exists(path(name))) << name;
  }
  expect_usage_error({kCatHead, "-o", path("out.off")}, "OFF cannot store texture coordinates");
}

TEST_F(CliUsage, UnknownOptionKeyIsNamed) {
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options", R"({"weights": {"aera": 1}})"},
                     "options.weights.aera");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options", R"({"sovler": {}})"},
                     "options.sovler");
}

TEST_F(CliUsage, BadOptionValueIsNamed) {
  expect_usage_error(
      {kCatHead, "-o", path("out.obj"), "--options", R"({"solver": {"max_iterations": -3}})"},
      "options.solver.max_iterations");
  expect_usage_error({kCatHead, "-o", path("out.obj"),
                      "--options="
                      R"({"structure": "hex"})"},
                     "options.structure");
}

TEST_F(CliUsage, OptionsSyntaxError) {
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options", R"({"weights": )"},
                     "invalid JSON");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options", "[1, 2]"}, "options");
}

TEST_F(CliUsage, OptionsFromFile) {
  write_file(path("opts.json"), "{\n  \"solver\": {\"bogus\": 1}\n}\n");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options", "@" + path("opts.json")},
                     "options.solver.bogus");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options", "@" + path("missing.json")},
                     "missing.json");
}

TEST_F(CliUsage, UnknownPreset) {
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--preset", "fastest"}, "--preset");
}

TEST_F(CliUsage, ConflictingPresetNamesBoth) {
  const RunResult r = run({kCatHead, "-o", path("out.obj"), "--preset", "lscm", "--options",
                           R"({"preset": "authalic"})"});
  EXPECT_EQ(r.code(), 2) << r.describe();
  EXPECT_TRUE(starts_with(r.err, "unfold: ")) << r.err;
  EXPECT_TRUE(contains(r.err, "--preset")) << r.err;
  EXPECT_TRUE(contains(r.err, "options.preset")) << r.err;
}

TEST_F(CliUsage, OptionErrorsComeBeforeInputErrors) {
  expect_usage_error(
      {path("missing.obj"), "-o", path("out.obj"), "--options", R"({"weights": {"aera": 1}})"},
      "options.weights.aera");
  expect_usage_error({path("missing.obj"), "-o", path("out.xyz")}, "out.xyz");
}

// ---------------------------------------------------------------- input (exit 3)

class CliInput : public CliTest {
 protected:
  void expect_bad_input(const std::vector<std::string>& args, const std::string& mention = "") {
    const RunResult r = run(args);
    EXPECT_EQ(r.code(), 3) << r.describe();
    EXPECT_TRUE(starts_with(r.err, "unfold: ")) << r.describe();
    if (!mention.empty()) {
      EXPECT_TRUE(contains(r.err, mention)) << r.describe();
    }
    EXPECT_TRUE(r.out.empty()) << r.describe();
  }
};

TEST_F(CliInput, NonexistentInput) {
  expect_bad_input({path("no_such_mesh.obj"), "-o", path("out.obj")}, "no_such_mesh.obj");
  EXPECT_FALSE(fs::exists(path("out.obj")));
}

TEST_F(CliInput, GarbageInput) {
  std::string garbage;
  unsigned state = 12345;
  for (int i = 0; i < 4096; ++i) {
    state = state * 1103515245u + 12345u;
    garbage.push_back(static_cast<char>(state >> 16));
  }
  for (const char* name : {"garbage.obj", "garbage.off", "garbage.ply", "garbage.bin", "garbage"}) {
    write_file(path(name), garbage);
    expect_bad_input({path(name), "-o", path("out.obj")});
  }
  write_file(path("empty.obj"), "");
  expect_bad_input({path("empty.obj"), "-o", path("out.obj")});
  write_file(path("text.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n");  // truncated
  expect_bad_input({path("text.off"), "-o", path("out.obj")});
  EXPECT_FALSE(fs::exists(path("out.obj")));
}

TEST_F(CliInput, ValidOptionsThenUnreadableInput) {
  // The options are accepted (exit 3, not 2): same preset twice, an options file, .OBJ case.
  write_file(path("opts.json"), R"({"weights": {"area": 2}, "solver": {"max_iterations": 5}})");
  expect_bad_input({path("missing.obj"), "-o", path("out.OBJ"), "--preset", "lscm", "--options",
                    R"({"preset": "lscm"})"});
  expect_bad_input({path("missing.obj"), "-o", path("out.ply"), "--options",
                    "@" + path("opts.json"), "--stats", path("stats.json"), "--quiet"});
  EXPECT_FALSE(fs::exists(path("stats.json")));
}

// ---------------------------------------------------------------- with the solver

class CliSolve : public CliTest {};

TEST_F(CliSolve, CatHeadToObj) {
  const std::string input = read_file(kCatHead);
  const std::size_t num_v = obj_statements(input, "v").size();
  const std::size_t num_f = obj_statements(input, "f").size();
  ASSERT_EQ(num_v, 131u);

  const RunResult r = run({kCatHead, "-o", path("out.obj")});
  ASSERT_EQ(r.code(), 0) << r.describe();
  const std::string obj = read_file(path("out.obj"));
  EXPECT_EQ(obj_statements(obj, "v").size(), num_v);
  EXPECT_EQ(obj_statements(obj, "vt").size(), num_v);
  EXPECT_EQ(obj_statements(obj, "f").size(), num_f);
  EXPECT_EQ(check_face_corners(obj, false), "");
  for (const auto& vt : obj_statements(obj, "vt")) {
    ASSERT_GE(vt.size(), 2u);
    EXPECT_TRUE(std::isfinite(std::strtod(vt[0].c_str(), nullptr)));
    EXPECT_TRUE(std::isfinite(std::strtod(vt[1].c_str(), nullptr)));
  }

  EXPECT_EQ(check_stats(r.out), "");
  const Json stats = Json::parse(r.out, nullptr, false);
  if (!stats.is_discarded()) {
    EXPECT_EQ(stats.value("faces", -1), static_cast<int>(num_f));
    EXPECT_EQ(stats.value("vertices", -1), static_cast<int>(num_v));
    EXPECT_EQ(stats.value("flipped_faces", -1), 0);
  }
  // stderr is not a terminal here: no progress line.
  EXPECT_FALSE(contains(r.err, "\r")) << r.err;
  EXPECT_FALSE(contains(r.err, "\033")) << r.err;
}

TEST_F(CliSolve, SameInputSameBytes) {
  for (const char* ext : {".obj", ".ply"}) {
    const std::string a = path(std::string("a") + ext), b = path(std::string("b") + ext);
    const RunResult r1 = run({kCatHead, "-o", a});
    const RunResult r2 = run({kCatHead, "-o", b});
    ASSERT_EQ(r1.code(), 0) << r1.describe();
    ASSERT_EQ(r2.code(), 0) << r2.describe();
    const std::string bytes = read_file(a);
    EXPECT_FALSE(bytes.empty());
    EXPECT_TRUE(bytes == read_file(b)) << ext << " outputs differ between two identical runs";
  }
}

TEST_F(CliSolve, StatsFile) {
  const RunResult r = run({kCatHead, "-o", path("out.obj"), "--stats", path("stats.json")});
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_TRUE(r.out.empty()) << "nothing on stdout with --stats: " << r.out;
  ASSERT_TRUE(fs::exists(path("stats.json")));
  EXPECT_EQ(check_stats(read_file(path("stats.json"))), "");
}

TEST_F(CliSolve, PlyOutput) {
  const RunResult r = run({kCatHead, "-o", path("out.ply"), "--quiet"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  const std::string ply = read_file(path("out.ply"));
  EXPECT_TRUE(starts_with(ply, "ply")) << ply.substr(0, 200);
  const std::string header = ply.substr(0, ply.find("end_header"));
  EXPECT_TRUE(contains(header, "element vertex 131")) << header;
  EXPECT_TRUE(contains(header, "element face 248")) << header;
  EXPECT_TRUE(contains(header, "property float s")) << header;
  EXPECT_TRUE(contains(header, "property float t")) << header;
  EXPECT_EQ(check_stats(r.out), "");
}

TEST_F(CliSolve, ObjKeepsNormalsGroupsAndMaterials) {
  // A 4x4-vertex grid patch (a disc), with a normal per corner, a group and a material.
  std::ostringstream obj;
  obj << "# test patch\nmtllib patch.mtl\no patch\n";
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 4; ++x) obj << "v " << x << " " << y << " " << 0.1 * ((x * y) % 3) << "\n";
  }
  obj << "vn 0 0 1\ng sheet\nusemtl paper\ns 1\n";
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 3; ++x) {
      const int a = 1 + y * 4 + x, b = a + 1, c = a + 5, d = a + 4;
      obj << "f " << a << "//1 " << b << "//1 " << c << "//1\n";
      obj << "f " << a << "//1 " << c << "//1 " << d << "//1\n";
    }
  }
  write_file(path("patch.obj"), obj.str());
  const RunResult r = run({path("patch.obj"), "-o", path("out.obj"), "--quiet"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  const std::string out = read_file(path("out.obj"));
  EXPECT_EQ(obj_statements(out, "vt").size(), 16u);
  EXPECT_EQ(obj_statements(out, "vn").size(), 1u);
  EXPECT_EQ(obj_statements(out, "f").size(), 18u);
  EXPECT_EQ(check_face_corners(out, true), "");
  EXPECT_TRUE(contains(out, "mtllib patch.mtl")) << out;
  EXPECT_TRUE(contains(out, "g sheet")) << out;
  EXPECT_TRUE(contains(out, "usemtl paper")) << out;
  EXPECT_TRUE(contains(out, "o patch")) << out;
}

TEST_F(CliSolve, EveryPresetRuns) {
  for (const char* preset :
       {"abf_like", "conformal_natural", "authalic", "riemann", "lscm", "harmonic"}) {
    const RunResult r = run({kCatHead, "-o", path("out.obj"), "--preset", preset});
    EXPECT_EQ(r.code(), 0) << preset << ": " << r.describe();
    EXPECT_EQ(check_stats(r.out), "") << preset;
  }
}

TEST_F(CliSolve, OptionsOverridePreset) {
  const RunResult r = run({kCatHead, "-o", path("out.obj"), "--preset", "abf_like", "--options",
                           R"({"solver": {"algorithm": "lbfgs", "max_iterations": 3}})"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  const Json stats = Json::parse(r.out, nullptr, false);
  ASSERT_FALSE(stats.is_discarded()) << r.out;
  EXPECT_LE(stats.value("iterations", 1000), 3) << r.out;
}

TEST_F(CliSolve, UnwritableOutput) {
  const RunResult r = run({kCatHead, "-o", path("no/such/dir/out.obj")});
  EXPECT_EQ(r.code(), 1) << r.describe();
  EXPECT_TRUE(starts_with(r.err, "unfold: ")) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(CliSolve, UnwritableStats) {
  const RunResult r =
      run({kCatHead, "-o", path("out.obj"), "--stats", path("no/such/dir/stats.json")});
  EXPECT_EQ(r.code(), 1) << r.describe();
  EXPECT_TRUE(starts_with(r.err, "unfold: ")) << r.err;
}

TEST_F(CliSolve, ClosedMeshBecomesAnAtlas) {
  const RunResult r = run({kClosed, "-o", path("out.obj")});
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_EQ(check_stats(r.out), "");
  const Json stats = Json::parse(r.out);
  EXPECT_GE(stats["charts"].get<int>(), 2);
  EXPECT_EQ(stats["chart_stats"].size(), stats["charts"].get<std::size_t>());
  // One vt per chart corner: more vt than v (seams), every face f v/vt with vt in range.
  const std::string input = read_file(kClosed);
  const std::string obj = read_file(path("out.obj"));
  const auto vts = obj_statements(obj, "vt");
  EXPECT_EQ(obj_statements(obj, "v").size(), obj_statements(input, "v").size());
  EXPECT_GT(vts.size(), obj_statements(obj, "v").size());
  for (const auto& vt : vts) {
    ASSERT_GE(vt.size(), 2u);
    for (int k = 0; k < 2; ++k) {
      const double x = std::stod(vt[k]);
      EXPECT_TRUE(x >= 0 && x <= 1) << x;
    }
  }
  for (const auto& f : obj_statements(obj, "f")) {
    for (std::size_t k = 0; k < f.size(); ++k) {
      const std::size_t slash = f[k].find('/');
      ASSERT_NE(slash, std::string::npos) << f[k];
      const long vt = std::stol(f[k].substr(slash + 1));
      EXPECT_TRUE(vt >= 1 && vt <= static_cast<long>(vts.size())) << f[k];
    }
  }
  // The atlas options are read (and checked) from --options.
  const RunResult bad = run({kClosed, "-o", path("out2.obj"), "--options",
                             R"({"packing": {"resolution": 5}})"});
  EXPECT_EQ(bad.code(), 2) << bad.describe();
  EXPECT_TRUE(contains(bad.err, "options.packing.resolution")) << bad.err;
}

// Runs unfold with stdin/stdout/stderr on a pseudo-terminal; returns everything it printed.
std::string run_on_terminal(const std::vector<std::string>& args, int* status) {
  std::vector<std::string> argv_strings = {kUnfold};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) return "forkpty failed";
  if (pid == 0) {
    execv(kUnfold.c_str(), argv.data());
    _exit(127);
  }
  std::string output;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kRunTimeoutS);
  for (;;) {
    pollfd p{master, POLLIN, 0};
    const int ready = poll(&p, 1, 100);
    if (ready > 0) {
      char buffer[4096];
      const ssize_t n = read(master, buffer, sizeof buffer);
      if (n <= 0) break;  // EIO once the child has closed the terminal
      output.append(buffer, static_cast<std::size_t>(n));
    } else if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      break;
    }
  }
  waitpid(pid, status, 0);
  close(master);
  return output;
}

TEST_F(CliSolve, ProgressOnlyOnATerminal) {
  int status = 0;
  std::string shown =
      run_on_terminal({kCatHead, "-o", path("out.obj"), "--stats", path("stats.json")}, &status);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status << "\n" << shown;
  EXPECT_TRUE(contains(shown, "unfold: ")) << shown;
  EXPECT_TRUE(contains(shown, "\033[K")) << "no progress line on a terminal:\n" << shown;

  shown = run_on_terminal(
      {kCatHead, "-o", path("out2.obj"), "--stats", path("stats2.json"), "--quiet"}, &status);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status << "\n" << shown;
  EXPECT_EQ(shown, "") << "--quiet must print nothing";
}

// ---------------------------------------------------------------- every file in bad/

std::vector<std::string> bad_meshes() {
  return corpus::files("bad");
}

class CliBadMeshes : public CliTest, public ::testing::WithParamInterface<std::string> {};

TEST_F(CliTest, BadMeshDirectoryIsThere) { EXPECT_GE(bad_meshes().size(), 13u); }

TEST_P(CliBadMeshes, ExitsZeroOrThreeWithoutCrashing) {
  const fs::path mesh = corpus::path("bad/" + GetParam());
  if (small_tests()) {
    const long faces = count_faces(mesh);
    if (faces > kSmallTestMaxFaces) {
      GTEST_SKIP() << GetParam() << ": " << faces << " faces (UNFOLD_SMALL_TESTS=1)";
    }
  }
  const RunResult r = run({mesh.string(), "-o", path("out.obj"), "--stats", path("stats.json")});
  ASSERT_TRUE(r.exited()) << GetParam() << ": " << r.describe();
  EXPECT_TRUE(r.code() == 0 || r.code() == 3) << GetParam() << ": " << r.describe();
  if (r.code() == 3) {
    EXPECT_TRUE(starts_with(r.err, "unfold: ")) << GetParam() << ": " << r.describe();
    EXPECT_FALSE(contains(r.err, "not implemented")) << GetParam() << ": " << r.describe();
    EXPECT_FALSE(fs::exists(path("out.obj"))) << GetParam();
  }
  if (r.code() == 0) {
    EXPECT_TRUE(fs::exists(path("out.obj"))) << GetParam();
    EXPECT_EQ(check_stats(read_file(path("stats.json"))), "") << GetParam();
  }
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Bad, CliBadMeshes, ::testing::ValuesIn(bad_meshes()), test_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(CliBadMeshes);

// ---------------------------------------------------------------- --repack (unfold/repack.h)

class CliRepack : public CliTest {
 protected:
  // The CLI's atlas of the closed test mesh: an OBJ with vt whose islands are its charts.
  std::string make_atlas() {
    const RunResult r = run({kClosed, "-o", path("atlas.obj"), "--stats", path("atlas.json")});
    EXPECT_EQ(r.code(), 0) << r.describe();
    return path("atlas.obj");
  }
};

TEST_F(CliRepack, ObjAtlasIsRepackedIntoTheSquare) {
  const std::string atlas = make_atlas();
  const Json atlas_stats = Json::parse(read_file(path("atlas.json")));
  const RunResult r = run({atlas, "-o", path("out.obj"), "--repack", "--options", R"({"packing": {"padding": 2}})"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  const Json stats = Json::parse(r.out);
  EXPECT_EQ(stats["mode"], "repack");
  EXPECT_EQ(stats["islands"], atlas_stats["charts"]) << stats.dump();
  EXPECT_EQ(stats["padding"], 2);
  EXPECT_LT(stats["max_shape_error"].get<double>(), 1e-9);
  EXPECT_GT(stats["packing_efficiency"].get<double>(), 0.3);
  const std::string in = read_file(atlas), out = read_file(path("out.obj"));
  EXPECT_EQ(obj_statements(out, "v"), obj_statements(in, "v"));
  EXPECT_EQ(obj_statements(out, "f").size(), obj_statements(in, "f").size());
  for (const auto& vt : obj_statements(out, "vt")) {
    for (int k = 0; k < 2; ++k) EXPECT_TRUE(std::stod(vt[k]) >= 0 && std::stod(vt[k]) <= 1) << vt[k];
  }
  // "mode": "repack" in the options is the same as the flag.
  const RunResult same = run({atlas, "-o", path("same.obj"), "--options", R"({"mode": "repack", "packing": {"padding": 2}})"});
  ASSERT_EQ(same.code(), 0) << same.describe();
  EXPECT_EQ(read_file(path("same.obj")), out);
}

TEST_F(CliRepack, MeshWithoutUvsIsRefused) {
  const RunResult r = run({kCatHead, "-o", path("out.obj"), "--repack"});
  EXPECT_EQ(r.code(), 3) << r.describe();
  EXPECT_TRUE(starts_with(r.err, "unfold: ")) << r.describe();
  EXPECT_TRUE(contains(r.err, "no texture coordinates to repack")) << r.describe();
  EXPECT_FALSE(fs::exists(path("out.obj")));
}

TEST_F(CliRepack, RepackKeysAreChecked) {
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--options", R"({"keep_stacked": false})"},
                     "options.keep_stacked: applies to mode repack only");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--repack", "--options", R"({"repack_scale": "big"})"},
                     "options.repack_scale");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--repack", "--options", R"({"mode": "unwrap"})"},
                     "--repack conflicts with options.mode");
  expect_usage_error({kCatHead, "-o", path("out.obj"), "--repack", "--options", R"({"source_texcoord": 1})"},
                     "options.source_texcoord: applies to glTF input only");
}

TEST_F(CliRepack, GltfTexcoordsAreRepackedIntoANewSet) {
  const std::string truck = corpus::path("gltf/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb").string();
  const RunResult r = run({truck, "-o", path("out.glb"), "--repack", "--options",
                           R"({"keep_stacked": true, "repack_scale": "texel_density"})"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  const Json stats = Json::parse(r.out);
  EXPECT_GT(stats["asset"]["repacked_primitives"].get<int>(), 0) << stats.dump();
  EXPECT_EQ(stats["repack_scale"], "texel_density");
  EXPECT_EQ(stats["meshes"][0]["primitives"][0]["texcoord_attribute"], "TEXCOORD_1") << stats.dump();
  EXPECT_TRUE(fs::exists(path("out.glb")));
  const RunResult missing = run({truck, "-o", path("bad.glb"), "--repack", "--options", R"({"source_texcoord": 5})"});
  EXPECT_EQ(missing.code(), 3) << missing.describe();
  EXPECT_TRUE(contains(missing.err, "TEXCOORD_5")) << missing.describe();
}

}  // namespace
