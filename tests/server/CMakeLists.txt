# Integration test: the real unfold-server on a free loopback port, driven by real curl and
# the client examples (curl.sh, python_client.py, node_client.mjs when node is there, the C++
# client). JSON bodies are checked against proto/schemas when Python's jsonschema is installed.
find_program(UNFOLD_CURL curl)
find_program(UNFOLD_JQ jq)
if(TARGET unfold-server AND UNFOLD_CURL AND UNFOLD_JQ)
  add_test(NAME server_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server_test.sh $<TARGET_FILE:unfold-server>
                   ${CMAKE_SOURCE_DIR} ${UNFOLD_TEST_DATA} $<TARGET_FILE:unfold-client-example>)
  set_tests_properties(server_test PROPERTIES TIMEOUT 300)
else()
  message(STATUS "server_test skipped (needs the unfold-server target, curl and jq)")
endif()

# The hostile-client suite (issue 16): the real server against token bypasses by path spelling,
# JSON nesting bombs, the voxel surfel bomb, slow clients, smuggling, disconnecting clients and
# 7,000 random and mutated bodies. About 150 s in Release; the sanitizer builds run its quick
# subset (fewer connections and bodies, no timing thresholds).
find_package(Python3 COMPONENTS Interpreter)
if(TARGET unfold-server AND Python3_Interpreter_FOUND)
  set(UNFOLD_HOSTILE_ARGS)
  if(UNFOLD_SANITIZE)
    set(UNFOLD_HOSTILE_ARGS --quick)
  endif()
  add_test(NAME hostile_test
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/hostile_test.py
                   $<TARGET_FILE:unfold-server> ${UNFOLD_TEST_DATA} ${UNFOLD_HOSTILE_ARGS})
  set_tests_properties(hostile_test PROPERTIES TIMEOUT 600)
endif()

# The Dockerfile, statically (no Docker engine here): dockerfile-utils lint, the issue's shape,
# the build steps CI runs, and every library the built binaries load installed by its runtime
# stage (tests/server/dockerfile_lint.py).
find_package(Python3 COMPONENTS Interpreter)
if(TARGET unfold-server AND Python3_Interpreter_FOUND)
  # Sanitizer builds load libasan / libubsan, which the image has no use for: the library check
  # is done on the Release binaries only.
  set(UNFOLD_LINT_BINARIES $<TARGET_FILE:unfold-server> $<TARGET_FILE:unfold>)
  if(UNFOLD_SANITIZE)
    set(UNFOLD_LINT_BINARIES)
  endif()
  add_test(NAME dockerfile_lint
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dockerfile_lint.py
                   ${CMAKE_SOURCE_DIR} ${UNFOLD_LINT_BINARIES})
  set_tests_properties(dockerfile_lint PROPERTIES TIMEOUT 120)
endif()

# The request-path fuzz target (request_fuzzer.cc): a replayer of the seeds in every build, and
# with clang and UNFOLD_BUILD_FUZZERS=ON a libFuzzer binary that scripts/fuzz.sh runs.
if(TARGET unfold_http)
  add_executable(request_fuzz_replay request_fuzzer.cc)
  target_link_libraries(request_fuzz_replay PRIVATE unfold_http unfold_warnings)
  unfold_link_thread_safe_blas(request_fuzz_replay)
  add_test(NAME request_fuzz_replay
           COMMAND request_fuzz_replay ${UNFOLD_FUZZ_LIMITS} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds)
  set_tests_properties(request_fuzz_replay PROPERTIES TIMEOUT 300)
  if(UNFOLD_BUILD_FUZZERS)
    add_executable(request_fuzzer request_fuzzer.cc)
    target_compile_definitions(request_fuzzer PRIVATE UNFOLD_LIBFUZZER)
    target_compile_options(request_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(request_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(request_fuzzer PRIVATE unfold_http)
    unfold_link_thread_safe_blas(request_fuzzer)
    # New inputs go to a scratch corpus in the build tree (libFuzzer writes to its first folder).
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus)
    add_test(NAME request_fuzzer
             COMMAND request_fuzzer -max_total_time=${UNFOLD_FUZZ_SECONDS} -seed=1 -max_len=65536
                     ${UNFOLD_FUZZ_LIMITS} ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus
                     ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds)
    set_tests_properties(request_fuzzer PROPERTIES TIMEOUT 300)
  endif()
endif()
