# The neutral scene message and the decoder sandbox (solver/scene), the assimp formats through
# the CLI (assimp_models_test: Debian's assimp-testmodels, skipped when not installed).
unfold_add_test(scene_message_test SOURCES scene_message_test.cc LIBS unfold_scene)
unfold_add_test(scene_asset_test SOURCES scene_asset_test.cc LIBS unfold_gltf unfold_scene)
if(TARGET unfold-decode)
  unfold_add_test(decode_sandbox_test SOURCES decode_sandbox_test.cc LIBS unfold_scene)
  add_dependencies(decode_sandbox_test unfold-decode)
endif()

# The fuzz target over the scene message: a replayer over seeds in every build, and with clang
# and UNFOLD_BUILD_FUZZERS=ON a libFuzzer binary (scripts/fuzz.sh).
add_executable(scene_fuzz_replay scene_fuzzer.cc)
target_link_libraries(scene_fuzz_replay PRIVATE unfold_scene unfold_warnings)
add_test(NAME scene_fuzz_replay COMMAND scene_fuzz_replay -rss_limit_mb=2048 -timeout=20
                                        ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds)
if(UNFOLD_BUILD_FUZZERS)
  add_executable(scene_fuzzer scene_fuzzer.cc)
  target_compile_definitions(scene_fuzzer PRIVATE UNFOLD_LIBFUZZER)
  target_compile_options(scene_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(scene_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(scene_fuzzer PRIVATE unfold_scene)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus)
  add_test(NAME scene_fuzzer
           COMMAND scene_fuzzer -max_total_time=${UNFOLD_FUZZ_SECONDS} -seed=1 -max_len=65536
                   -rss_limit_mb=2048 -timeout=20 ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds)
  set_tests_properties(scene_fuzzer PROPERTIES TIMEOUT 300)
endif()

if(TARGET unfold-decode)
  set(UNFOLD_NODE_MODULES "${CMAKE_SOURCE_DIR}/tools/node/node_modules" CACHE PATH
      "node_modules with gltf-validator and @gltf-transform (scripts/install-node-tools.sh)")
  unfold_add_test(assimp_models_test SOURCES assimp_models_test.cc LIBS unfold_scene nlohmann_json::nlohmann_json)
  target_compile_definitions(assimp_models_test PRIVATE UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}")
  add_dependencies(assimp_models_test unfold unfold-decode)
endif()
