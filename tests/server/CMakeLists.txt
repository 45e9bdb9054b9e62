# Integration test: the real unfold-server on a free loopback port, driven by real curl and
# the client examples (curl.sh, python_client.py, node_client.mjs when node is there, the C++
# client). JSON bodies are checked against proto/schemas when Python's jsonschema is installed.
find_program(UNFOLD_CURL curl)
find_program(UNFOLD_JQ jq)
if(TARGET unfold-server AND UNFOLD_CURL AND UNFOLD_JQ)
  add_test(NAME server_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server_test.sh $<TARGET_FILE:unfold-server>
                   ${CMAKE_SOURCE_DIR} ${UNFOLD_MESH_DIR} $<TARGET_FILE:unfold-client-example>)
  set_tests_properties(server_test PROPERTIES TIMEOUT 300)
else()
  message(STATUS "server_test skipped (needs the unfold-server target, curl and jq)")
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
