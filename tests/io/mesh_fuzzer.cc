// Fuzz target for the native mesh readers (solver/io: OBJ, OFF in text and binary, PLY in ASCII
// and both binary byte orders, STL binary and ASCII): read_mesh_bytes with a format hint picked
// from the input's size (none: the reader sniffs the content; or each format by name), so every
// reader sees every input. A read mesh must be consistent: face offsets ending at the index
// count, every index naming a vertex, finite positions; anything else traps.
//
// With clang and -DUNFOLD_BUILD_FUZZERS=ON this is a libFuzzer binary (scripts/fuzz.sh runs it
// for a fixed time from tests/io/fuzz_seeds); in every other build the same function is driven
// by a main() that replays the seeds whole and cut (mesh_fuzz_replay, a test under the
// sanitizer build).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "unfold/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static const char* const kHints[] = {"", "obj", "off", "ply", "stl"};
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  unfold::StatusOr<unfold::io::MeshFile> file =
      unfold::io::read_mesh_bytes(bytes, kHints[size % 5]);
  if (!file.ok()) return 0;
  const unfold::PolygonMesh& m = file->mesh;
  if (m.face_offsets.empty() || m.face_offsets.front() != 0 ||
      m.face_offsets.back() != static_cast<int>(m.face_indices.size()))
    __builtin_trap();
  for (std::size_t f = 0; f + 1 < m.face_offsets.size(); ++f)
    if (m.face_offsets[f + 1] - m.face_offsets[f] < 3) __builtin_trap();
  for (int v : m.face_indices)
    if (v < 0 || static_cast<std::size_t>(v) >= m.positions.size()) __builtin_trap();
  for (const auto& p : m.positions)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) __builtin_trap();
  return 0;
}

#ifndef UNFOLD_LIBFUZZER
#include "../fuzz_replay.h"

// mesh_fuzz_replay [-rss_limit_mb=N] [-timeout=S] PATH...: every file whole and cut at three
// lengths.
int main(int argc, char** argv) {
  return unfold::fuzz::replay_main(argc, argv, "mesh_fuzzer", unfold::fuzz::whole_and_cuts);
}
#endif
