// Fuzz target for the glTF / GLB reader (and through it the Draco decoder), plus the raw Draco
// decoder. The first byte picks the target: 'D' raw Draco bytes, anything else a glTF asset
// (GLB when it starts with "glTF") that is read and, when it reads, unwrapped.
//
// With clang and -DUNFOLD_BUILD_FUZZERS=ON this is a libFuzzer binary (CI runs it for a fixed
// time, see tests/gltf/CMakeLists.txt). Without libFuzzer the same function is driven by a
// main() that replays the files and folders given on the command line (a regression test that
// runs under the sanitizer build).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "draco_codec.h"
#include "unfold/gltf/gltf_asset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  using namespace unfold;
  using namespace unfold::gltf;
  if (size > 0 && data[0] == 'D') {
    std::vector<uint8_t> bytes(data + 1, data + size);
    int points = 0, faces = 0;
    (void)decode_draco_bytes(bytes, &points, &faces);
    return 0;
  }
  ReadLimits limits;
  limits.max_file_bytes = 1 << 20;
  StatusOr<Asset> asset =
      read_asset_from_memory(std::string(reinterpret_cast<const char*>(data), size), "", limits);
  if (!asset.ok()) return 0;
  UnwrapOptions options;
  options.parameterize.solver.max_iterations = 3;
  // About half the inputs also go through the texture bake (images decoded, re-sampled at 64^2).
  if ((size / 4) % 2 == 1) {
    options.overwrite = options.bake = true;
    options.atlas.packing.resolution = 64;
  }
  (void)unwrap_asset(&*asset, options);
  return 0;
}

#ifndef UNFOLD_LIBFUZZER
#include "../fuzz_replay.h"

// gltf_fuzz_replay [-rss_limit_mb=N] [-timeout=S] PATH...: every file whole, cut at three
// lengths, and as raw Draco.
int main(int argc, char** argv) {
  return unfold::fuzz::replay_main(argc, argv, "gltf_fuzzer", [](const std::string& bytes) {
    std::vector<std::string> inputs = unfold::fuzz::whole_and_cuts(bytes);
    inputs.push_back("D" + bytes);
    return inputs;
  });
}
#endif
