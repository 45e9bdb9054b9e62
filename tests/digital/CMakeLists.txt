# Digital surfaces: surfel extraction, normals, the digital structure, voxel file readers.
unfold_add_test(digital_surface_test SOURCES digital_surface_test.cc LIBS unfold_solver)
# The readers and the textured GLB; the Khronos validator through tests/gltf's helpers.
unfold_add_test(voxel_io_test SOURCES voxel_io_test.cc ${CMAKE_SOURCE_DIR}/tests/gltf/gltf_test_util.cc
                LIBS unfold_voxel unfold_gltf unfold_solver)
target_include_directories(voxel_io_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src ${CMAKE_SOURCE_DIR}/tests/gltf)
target_compile_definitions(voxel_io_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_SOURCE_DIR}/tests/gltf")
# The CLI on voxel input (runs the built `unfold`).
unfold_add_test(voxel_cli_test SOURCES voxel_cli_test.cc ${CMAKE_SOURCE_DIR}/tests/gltf/gltf_test_util.cc
                LIBS unfold_voxel unfold_gltf unfold_solver)
target_include_directories(voxel_cli_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src ${CMAKE_SOURCE_DIR}/tests/gltf)
target_compile_definitions(voxel_cli_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_SOURCE_DIR}/tests/gltf")
add_dependencies(voxel_cli_test unfold)
unfold_add_test(quad_meshes_test SOURCES quad_meshes_test.cc LIBS unfold_io unfold_solver)
# Closed .vox models through the atlas (runs the built `unfold`; PNG read back with zlib here).
find_package(ZLIB REQUIRED)
unfold_add_test(voxel_atlas_test SOURCES voxel_atlas_test.cc ${CMAKE_SOURCE_DIR}/tests/gltf/gltf_test_util.cc
                LIBS unfold_voxel unfold_gltf unfold_solver ZLIB::ZLIB)
target_include_directories(voxel_atlas_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src ${CMAKE_SOURCE_DIR}/tests/gltf)
target_compile_definitions(voxel_atlas_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_SOURCE_DIR}/tests/gltf")
add_dependencies(voxel_atlas_test unfold)
