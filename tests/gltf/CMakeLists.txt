# glTF / GLB / Draco tests. The round trips run the Khronos glTF-Validator and gltf-transform
# from tools/node (scripts/install-node-tools.sh): missing tools fail the tests under CI=true and
# skip them (with a message) otherwise.
set(UNFOLD_NODE_MODULES "${CMAKE_SOURCE_DIR}/tools/node/node_modules" CACHE PATH
    "node_modules with gltf-validator and @gltf-transform (scripts/install-node-tools.sh)")

unfold_add_test(gltf_test SOURCES gltf_test.cc gltf_test_util.cc LIBS unfold_gltf unfold_solver)
target_include_directories(gltf_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src)
target_compile_definitions(gltf_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

unfold_add_test(gltf_cli_test SOURCES gltf_cli_test.cc gltf_test_util.cc LIBS unfold_gltf unfold_solver)
target_include_directories(gltf_cli_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src)
target_compile_definitions(gltf_cli_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(gltf_cli_test unfold)

# "bake": true (texture re-sampling onto the new UVs): the colour check on Duck, BoxTextured and
# CesiumMilkTruck, wrap modes, image decoding errors.
find_package(ZLIB REQUIRED)  # bake_test writes PNG headers with their CRC
find_package(JPEG REQUIRED)  # and a JPEG to decode
unfold_add_test(bake_test SOURCES bake_test.cc gltf_test_util.cc LIBS unfold_gltf unfold_uvimage unfold_solver ZLIB::ZLIB JPEG::JPEG)
target_include_directories(bake_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src)
target_compile_definitions(bake_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# The fuzz target. Always built as a corpus replayer over the samples (runs in every build,
# sanitizers included); with clang and UNFOLD_BUILD_FUZZERS=ON also as a libFuzzer binary that
# ctest runs for a short, fixed time from the same corpus.
add_executable(gltf_fuzz_replay gltf_fuzzer.cc)
target_include_directories(gltf_fuzz_replay PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src)
target_link_libraries(gltf_fuzz_replay PRIVATE unfold_gltf unfold_warnings)
# fuzz_regressions/: inputs the fuzzer once failed on (pack-needle-chart-oom.bin: a needle chart
# whose unturned footprint was millions of texels wide, 2 GB of column arrays). The replay runs
# under the fuzzer's limits (UNFOLD_FUZZ_LIMITS: memory and per-input time; the slowest input
# takes 0.3 s in Release, peak RSS 23 MB) and fails on a missing path or no file.
set(UNFOLD_FUZZ_LIMITS -rss_limit_mb=2048 -timeout=20)
# The samples of tests/data, and of the optional corpus when it is there.
set(UNFOLD_GLTF_SAMPLE_DIRS ${UNFOLD_TEST_DATA}/gltf)
if(EXISTS ${UNFOLD_MESH_DIR}/gltf)
  list(APPEND UNFOLD_GLTF_SAMPLE_DIRS ${UNFOLD_MESH_DIR}/gltf)
endif()
add_test(NAME gltf_fuzz_replay COMMAND gltf_fuzz_replay ${UNFOLD_FUZZ_LIMITS} ${UNFOLD_GLTF_SAMPLE_DIRS}
                                       ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions)
set_tests_properties(gltf_fuzz_replay PROPERTIES TIMEOUT 600)

option(UNFOLD_BUILD_FUZZERS "Build the libFuzzer targets (clang only)" OFF)
if(UNFOLD_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "UNFOLD_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_executable(gltf_fuzzer gltf_fuzzer.cc)
  target_include_directories(gltf_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src)
  target_compile_definitions(gltf_fuzzer PRIVATE UNFOLD_LIBFUZZER)
  target_compile_options(gltf_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(gltf_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(gltf_fuzzer PRIVATE unfold_gltf)
  set(UNFOLD_FUZZ_SECONDS 30 CACHE STRING "How long ctest runs each fuzzer")
  # libFuzzer writes the inputs it finds into its first corpus folder: a scratch one in the
  # build tree, never the read-only shared meshes or the source tree.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus)
  add_test(NAME gltf_fuzzer
           COMMAND gltf_fuzzer -max_total_time=${UNFOLD_FUZZ_SECONDS} -seed=1 -max_len=262144
                   ${UNFOLD_FUZZ_LIMITS} ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus
                   ${UNFOLD_TEST_DATA}/gltf/special ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions)
  set_tests_properties(gltf_fuzzer PROPERTIES TIMEOUT 300)
endif()
