// The decoder sandbox (unfold/scene/decode_sandbox.h) with the real unfold-decode child: a file
// decodes; a child made to abort, crash, allocate without bound or hang (its test hook,
// UNFOLD_DECODE_TEST_FAULT) becomes a clear kInvalidMesh naming the format, and the next decode
// in the same process works; a child that writes garbage is refused by the parser; a missing
// decoder is kIoError.
#include "unfold/scene/decode_sandbox.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "unfold/scene/assimp_formats.h"

namespace unfold::scene {
namespace {

const std::string kDecoder = std::string(UNFOLD_BIN_DIR) + "/unfold-decode";

std::string quad_ac() {
  std::ifstream in(std::string(UNFOLD_SOURCE_DIR) + "/tests/data/assimp/quad.ac", std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

DecoderOptions options() {
  DecoderOptions o;
  o.decoder_path = kDecoder;
  return o;
}

class DecodeSandbox : public ::testing::Test {
 protected:
  void TearDown() override { unsetenv("UNFOLD_DECODE_TEST_FAULT"); }
  void expect_quad_decodes() {
    DecodeReport report;
    StatusOr<Scene> s = decode_in_sandbox(quad_ac(), "ac", options(), &report);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    ASSERT_EQ(s->meshes.size(), 1u);
    EXPECT_EQ(s->meshes[0].num_vertices(), 4u);
    EXPECT_EQ(s->meshes[0].num_triangles(), 2u);
    ASSERT_EQ(s->meshes[0].uv_sets.size(), 1u);
    ASSERT_EQ(s->materials.size(), 1u + (s->meshes[0].material == 1 ? 1u : 0u));
    EXPECT_EQ(s->materials[s->meshes[0].material].base_color[0], 1.0f);
    EXPECT_EQ(s->materials[s->meshes[0].material].base_color[1], 0.0f);
    EXPECT_GT(report.message_bytes, 0u);
    std::printf("network isolated: %s, %.3f s\n", report.network_isolated ? "yes" : "no",
                report.seconds);
  }
};

TEST_F(DecodeSandbox, DecodesAFile) { expect_quad_decodes(); }

TEST_F(DecodeSandbox, ImporterErrorIsInvalidMeshNamingTheFormat) {
  StatusOr<Scene> s = decode_in_sandbox("this is not a 3ds file at all", "3ds", options());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidMesh);
  EXPECT_EQ(s.status().message().rfind("the 3DS decoder could not read the file: ", 0), 0u)
      << s.status().message();
  s = decode_in_sandbox("", "fbx", options());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("the file is empty"), std::string::npos);
}

TEST_F(DecodeSandbox, AbortAndCrashAreKillsBySignal) {
  setenv("UNFOLD_DECODE_TEST_FAULT", "abort", 1);
  StatusOr<Scene> s = decode_in_sandbox(quad_ac(), "fbx", options());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidMesh);
  EXPECT_EQ(s.status().message(), "the FBX decoder failed: killed by signal 6 (SIGABRT)");
  setenv("UNFOLD_DECODE_TEST_FAULT", "segv", 1);
  s = decode_in_sandbox(quad_ac(), "dae", options());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), "the DAE decoder failed: killed by signal 11 (SIGSEGV)");
  unsetenv("UNFOLD_DECODE_TEST_FAULT");
  expect_quad_decodes();
}

TEST_F(DecodeSandbox, UnboundedAllocationHitsTheMemoryLimit) {
  // (An ASan build of unfold-decode cannot run under RLIMIT_AS: its hook stops itself at the
  // limit, decode_main.cc. This Release-build test is the one that shows RLIMIT_AS at work.)
  setenv("UNFOLD_DECODE_TEST_FAULT", "alloc", 1);
  DecoderOptions o = options();
  o.max_address_space = std::size_t{256} << 20;
  StatusOr<Scene> s = decode_in_sandbox(quad_ac(), "fbx", o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), "the FBX decoder failed: exceeded its memory limit of 256 MiB");
  unsetenv("UNFOLD_DECODE_TEST_FAULT");
  expect_quad_decodes();
}

TEST_F(DecodeSandbox, HangIsKilledAtTheTimeout) {
  setenv("UNFOLD_DECODE_TEST_FAULT", "hang", 1);
  DecoderOptions o = options();
  o.timeout_seconds = 1;
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<Scene> s = decode_in_sandbox(quad_ac(), "x", o);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), "the X decoder failed: timed out after 1 s");
  EXPECT_LT(took, 10.0);
  unsetenv("UNFOLD_DECODE_TEST_FAULT");
  expect_quad_decodes();
}

TEST_F(DecodeSandbox, MarkerSelectsTheFaultPerInput) {
  setenv("UNFOLD_DECODE_TEST_FAULT", "marker", 1);
  StatusOr<Scene> s = decode_in_sandbox("unfold-decode-test-fault: abort\n", "fbx", options());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("SIGABRT"), std::string::npos);
  expect_quad_decodes();  // no marker: decoded as usual, with the hook on
}

TEST_F(DecodeSandbox, GarbageOutputIsAnInvalidScene) {
  DecoderOptions o = options();
  o.decoder_path = "/bin/echo";  // exits 0 having written its arguments: not a scene message
  StatusOr<Scene> s = decode_in_sandbox(quad_ac(), "fbx", o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(
      s.status().message(),
      "the FBX decoder wrote an invalid scene: scene message: no 'UNFSCENE' magic at the start");
}

TEST_F(DecodeSandbox, OutputCapKillsTheChild) {
  // A stand-in decoder that writes without end.
  const std::string script = std::string(UNFOLD_BIN_DIR) + "/decode_sandbox_test_flood.sh";
  {
    std::ofstream out(script);
    out << "#!/bin/sh\nexec cat /dev/zero\n";
  }
  ASSERT_EQ(chmod(script.c_str(), 0755), 0);
  DecoderOptions o = options();
  o.decoder_path = script;
  o.max_output_bytes = 16;
  StatusOr<Scene> s = decode_in_sandbox(quad_ac(), "ac", o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), "the AC decoder failed: it wrote more than 16 bytes");
}

TEST_F(DecodeSandbox, MissingDecoderIsIoError) {
  DecoderOptions o = options();
  o.decoder_path = "/nonexistent/unfold-decode";
  StatusOr<Scene> s = decode_in_sandbox(quad_ac(), "fbx", o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kIoError);
  EXPECT_NE(s.status().message().find("the FBX decoder is not available"), std::string::npos);
  EXPECT_EQ(decode_in_sandbox("x", "../fbx", options()).status().code(),
            StatusCode::kInvalidArgument);
}

// The routed list (assimp_formats.cc, no assimp) against the decoder's own: every routed
// extension is one assimp reads, and every one assimp reads is routed or native.
TEST(AssimpFormatList, MatchesTheDecoder) {
  FILE* p = popen((kDecoder + " --list-extensions").c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::set<std::string> listed;
  char line[256];
  while (std::fgets(line, sizeof line, p)) {
    std::string s(line);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    listed.insert(s);
  }
  ASSERT_EQ(pclose(p), 0);
  ASSERT_FALSE(listed.empty());
  for (const AssimpFormat& f : assimp_formats()) EXPECT_TRUE(listed.count(f.name)) << f.name;
  const std::set<std::string> native = {"obj",  "off", "ply", "stl",
                                        "gltf", "glb", "xml", "mesh.xml"};
  for (const std::string& e : listed) {
    if (native.count(e)) continue;
    EXPECT_NE(assimp_format_for_path("f." + e), nullptr)
        << e << " is read by assimp but not routed";
  }
}

}  // namespace
}  // namespace unfold::scene
