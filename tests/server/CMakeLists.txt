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
  if(TARGET unfold-decode)
    list(APPEND UNFOLD_LINT_BINARIES $<TARGET_FILE:unfold-decode>)
  endif()
  if(UNFOLD_SANITIZE)
    set(UNFOLD_LINT_BINARIES)
  endif()
  add_test(NAME dockerfile_lint
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dockerfile_lint.py
                   ${CMAKE_SOURCE_DIR} ${UNFOLD_LINT_BINARIES})
  set_tests_properties(dockerfile_lint PROPERTIES TIMEOUT 120)
endif()

# parse_submission moves the upload's bytes to the decoder without a copy (submission_test.cc).
if(TARGET unfold_http)
  unfold_add_test(submission_test SOURCES submission_test.cc LIBS unfold_http)
  unfold_link_thread_safe_blas(submission_test)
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

# The multi-replica mode on Redis Streams (tests/server/redis_test.py): a real redis-server on a
# free loopback port (AOF, its own folder) and api and worker replicas of the real server
# against it: mixed jobs byte-identical to the CLI's, a worker SIGKILLed mid-job (reclaimed,
# attempts 2), the api replica SIGKILLed (nothing lost), cancel and server-sent events across
# replicas, one Idempotency-Key on two replicas, a Redis outage with jobs queued, and a job that
# fails as worker-lost. About 40 s in Release; the sanitizer builds run it with --quick (fewer
# jobs, no timing thresholds).
# Without redis-server the test is skipped, except under CI (CI=true at configure time), which
# installs it: there the test is registered and fails, saying what is missing.
find_program(UNFOLD_REDIS_SERVER redis-server)
find_package(Python3 COMPONENTS Interpreter)
if(TARGET unfold-server AND TARGET unfold AND Python3_Interpreter_FOUND
   AND (UNFOLD_REDIS_SERVER OR "$ENV{CI}" STREQUAL "true"))
  set(UNFOLD_REDIS_TEST_ARGS)
  if(UNFOLD_SANITIZE)
    set(UNFOLD_REDIS_TEST_ARGS --quick)
  endif()
  if(UNFOLD_REDIS_SERVER)
    list(APPEND UNFOLD_REDIS_TEST_ARGS --redis-server=${UNFOLD_REDIS_SERVER})
  else()
    # CI without redis-server: the script reports it and fails.
    list(APPEND UNFOLD_REDIS_TEST_ARGS --redis-server=redis-server-not-found-at-configure-time)
  endif()
  add_test(NAME redis_test
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/redis_test.py
                   $<TARGET_FILE:unfold-server> $<TARGET_FILE:unfold> ${UNFOLD_TEST_DATA}
                   ${UNFOLD_REDIS_TEST_ARGS})
  set_tests_properties(redis_test PROPERTIES TIMEOUT 300)
else()
  message(STATUS "redis_test skipped (needs the unfold-server and unfold targets, Python 3 and "
                 "redis-server; Debian: apt-get install redis-server)")
endif()

# deploy/ statically (no Docker engine or cluster here): the Compose file and the Kubernetes
# manifests of the Redis replicas parse, set only variables unfold-server reads (taken from
# server/src/config.cc) and agree with each other and the server on roles, ports, probes, Redis
# persistence, the stream and group names and KEDA's target (tests/server/deploy_lint.py). Needs
# only Python 3 with yaml (python3-yaml); without it the test is skipped, except under CI=true
# where it runs and fails.
find_package(Python3 COMPONENTS Interpreter)
set(UNFOLD_PYTHON_YAML_RC 1)
if(Python3_Interpreter_FOUND)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import yaml"
                  RESULT_VARIABLE UNFOLD_PYTHON_YAML_RC OUTPUT_QUIET ERROR_QUIET)
endif()
if(Python3_Interpreter_FOUND AND (UNFOLD_PYTHON_YAML_RC EQUAL 0 OR "$ENV{CI}" STREQUAL "true"))
  add_test(NAME deploy_lint
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/deploy_lint.py ${CMAKE_SOURCE_DIR})
  set_tests_properties(deploy_lint PROPERTIES TIMEOUT 60)
elseif("$ENV{CI}" STREQUAL "true")
  message(FATAL_ERROR "deploy_lint needs Python 3 (with yaml: python3-yaml)")
else()
  message(STATUS "deploy_lint skipped (needs Python 3 with yaml: apt-get install python3-yaml)")
endif()

# GET /v1/jobs/{id}/uv.png (issue 19) against the real server for a disc OBJ, a closed OBJ (an
# atlas) and a .vox: the PNG's size, not blank, chart colours = charts covering a pixel (counted
# by the script's own rasteriser from the OBJ result), the same bytes twice and from
# `unfold --uv-png`; 400 / 404 / 409 / 304 (tests/server/uv_png_test.py). About 5 s.
find_package(Python3 COMPONENTS Interpreter)
if(TARGET unfold-server AND TARGET unfold AND Python3_Interpreter_FOUND)
  add_test(NAME uv_png_test
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/uv_png_test.py
                   $<TARGET_FILE:unfold-server> $<TARGET_FILE:unfold> ${UNFOLD_TEST_DATA})
  set_tests_properties(uv_png_test PROPERTIES TIMEOUT 120)
endif()

# The web page's routes (issue 19, docs/web.md) against the real server: / and every /ui/ file
# with the page's headers (CSP, nosniff, no-referrer, no-cache, strong ETag, Vary), 304 on
# If-None-Match, gzip bodies, HEAD, every import and URL target of the served scripts,
# /ui/config.json with and without --token, no token on the page while /v1 keeps needing it (path
# spellings included), 404 problems; with redis-server, a worker replica's 404 on the page and a
# job's result.formats across replicas (tests/server/web_static_test.py). About 3 s.
find_package(Python3 COMPONENTS Interpreter)
if(TARGET unfold-server AND Python3_Interpreter_FOUND)
  set(UNFOLD_WEB_STATIC_ARGS)
  if(UNFOLD_REDIS_SERVER)
    set(UNFOLD_WEB_STATIC_ARGS --redis-server=${UNFOLD_REDIS_SERVER})
  endif()
  add_test(NAME web_static_test
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/web_static_test.py
                   $<TARGET_FILE:unfold-server> ${CMAKE_SOURCE_DIR} ${UNFOLD_TEST_DATA}
                   ${UNFOLD_WEB_STATIC_ARGS})
  set_tests_properties(web_static_test PROPERTIES TIMEOUT 60)
endif()
