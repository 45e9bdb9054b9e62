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
