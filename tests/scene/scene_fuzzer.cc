// Fuzz target over the neutral scene message (unfold/scene/scene_message.h), the bytes the
// decoder child writes: whatever they are, decode_scene_message refuses them or returns a scene
// that passes validate_scene and encodes back to the same bytes. Built as a libFuzzer binary
// with UNFOLD_BUILD_FUZZERS (scripts/fuzz.sh), else as a replayer over fuzz_seeds/ (messages
// unfold-decode wrote for tests/data/assimp/quad.ac and two assimp test models), each whole and
// cut short.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "unfold/scene/scene_message.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  unfold::scene::SceneLimits limits;
  limits.max_message_bytes = std::size_t{1} << 24;
  uint32_t flags = 0;
  unfold::StatusOr<unfold::scene::Scene> scene =
      unfold::scene::decode_scene_message(bytes, limits, &flags);
  if (!scene.ok()) return 0;
  if (!unfold::scene::validate_scene(*scene, limits).ok()) std::abort();
  if (unfold::scene::encode_scene_message(*scene, flags) != bytes) std::abort();
  return 0;
}

#ifndef UNFOLD_LIBFUZZER
#include "../fuzz_replay.h"

int main(int argc, char** argv) {
  return unfold::fuzz::replay_main(argc, argv, "scene_fuzzer", [](const std::string& bytes) {
    return unfold::fuzz::whole_and_cuts(bytes);
  });
}
#endif
