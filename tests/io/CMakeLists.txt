unfold_add_test(io_test SOURCES io_test.cc LIBS unfold_io)

# The mesh-reader fuzz target (mesh_fuzzer.cc): a replayer of tests/io/fuzz_seeds in every build
# (whole and cut), and with clang and UNFOLD_BUILD_FUZZERS=ON a libFuzzer binary that
# scripts/fuzz.sh runs for a fixed time.
set(UNFOLD_MESH_FUZZ_LIMITS -rss_limit_mb=2048 -timeout=20)
add_executable(mesh_fuzz_replay mesh_fuzzer.cc)
target_link_libraries(mesh_fuzz_replay PRIVATE unfold_io unfold_warnings)
add_test(NAME mesh_fuzz_replay
         COMMAND mesh_fuzz_replay ${UNFOLD_MESH_FUZZ_LIMITS} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds)
set_tests_properties(mesh_fuzz_replay PROPERTIES TIMEOUT 120)
if(UNFOLD_BUILD_FUZZERS)
  add_executable(mesh_fuzzer mesh_fuzzer.cc)
  target_compile_definitions(mesh_fuzzer PRIVATE UNFOLD_LIBFUZZER)
  target_compile_options(mesh_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(mesh_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(mesh_fuzzer PRIVATE unfold_io)
  # New inputs go to a scratch corpus in the build tree (libFuzzer writes to its first folder).
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus)
  add_test(NAME mesh_fuzzer
           COMMAND mesh_fuzzer -max_total_time=${UNFOLD_FUZZ_SECONDS} -seed=1 -max_len=65536
                   ${UNFOLD_MESH_FUZZ_LIMITS} ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds)
  set_tests_properties(mesh_fuzzer PROPERTIES TIMEOUT 300)
endif()
