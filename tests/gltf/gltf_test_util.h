// Helpers shared by the glTF tests: the sample fixture, the Node tools (Khronos validator,
// gltf-transform), a generated disc asset with many attribute kinds, and an independent
// triangle expansion of primitives.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model.h"

#include "../corpus.h"

namespace unfold::gltf::test {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// Every .gltf / .glb under the corpus's gltf/ (tests/corpus.h; special/ included), sorted.
std::vector<fs::path> sample_files();
// A readable test name for a sample path ("Duck_glTF_Draco_Duck_gltf").
std::string sample_name(const fs::path& path);
bool small_tests();  // UNFOLD_SMALL_TESTS=1

// The node_modules folder with the tools (UNFOLD_NODE_MODULES env var, else as configured).
std::string node_modules();
// Empty when node, gltf-validator and @gltf-transform are there, else why not.
std::string node_tools_missing();
// FAILs under CI=true, else skips, when the Node tools are missing.
#define UNFOLD_REQUIRE_NODE_TOOLS()                                                         \
  do {                                                                                      \
    const std::string why = ::unfold::gltf::test::node_tools_missing();                     \
    if (!why.empty()) {                                                                     \
      if (std::getenv("CI") != nullptr) FAIL() << why << " (run scripts/install-node-tools.sh)"; \
      GTEST_SKIP() << why << " (run scripts/install-node-tools.sh)";                        \
    }                                                                                       \
  } while (0)

// Runs a shell command; returns its stdout, *rc its exit status.
std::string run_capture(const std::string& command, int* rc);
// The Khronos validator's summary: {errors, warnings, infos, messages} (errors -1: it failed).
Json validate(const fs::path& file);
// gltf-transform's decoding (Draco included): {meshes: [{primitives: [{mode, indices?,
// attributes: {NAME: {size, values}}}]}]}; null when it fails.
Json decode_with_gltf_transform(const fs::path& file);

struct DiscOptions {
  int n = 12;                 // grid vertices per side
  bool morph_target = true;   // a sparse POSITION morph target
  bool nan_position = false;  // corrupt one position (for error tests)
  int index_past_end = -1;    // >= 0: this index is set past the vertex count
  bool skinned = false;       // JOINTS_0 / WEIGHTS_0 on two joints, a skin on the one mesh node
};
// A GLB: one mesh (instanced by two nodes) made of two primitives that cover a curved grid
// (a disc) and duplicate the vertices where they meet; attributes NORMAL, TEXCOORD_0,
// TEXCOORD_1 (normalized ushort), COLOR_0 (normalized ubyte VEC3: padded stride); primitive 1
// is not indexed; a textured material (data-URI PNG) on TEXCOORD_0. `skinned`: JOINTS_0 (ubyte,
// 4-byte stride) and WEIGHTS_0 (float) blending two joints along x, a skin with inverse bind
// matrices, and one mesh node instead of two (a skinned mesh ignores its node's transform).
std::string make_disc_glb(const DiscOptions& options = {});

std::string read_file(const fs::path& path);
void write_file(const fs::path& path, const std::string& bytes);
fs::path temp_dir(const std::string& name);  // fresh, under the build tree

// Triangle corners of a primitive (input vertex indices) expanded independently of the
// library: TRIANGLES / STRIP / FAN, indexed or not, triangles repeating an index dropped.
std::vector<uint32_t> triangle_corners(const tinygltf::Model& model, const tinygltf::Primitive& p);
// Raw bytes of element i of an accessor read by the library.
std::string element(const AccessorData& data, uint32_t i);

}  // namespace unfold::gltf::test
