# The atlas path: repair, charts, packing (unfold/atlas.h), with independent layout checks.
unfold_add_test(atlas_test SOURCES atlas_test.cc LIBS unfold_solver unfold_io unfold_json unfold_platform)
# (Charts laid out on two threads: a thread-safe BLAS, as the CLI's.)
unfold_link_thread_safe_blas(atlas_test)
# (The chart growing tests reach into solver/src for the internal stage.)
target_include_directories(atlas_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/src)

# The packing stage: its floor on the closed meshes, gaps by exact distances, texel density.
unfold_add_test(pack_test SOURCES pack_test.cc LIBS unfold_solver unfold_io)
target_include_directories(pack_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/src)

# bench/atlas_vs_xatlas.sh measures both tools' glTF outputs with this one program.
add_executable(atlas_measure ${CMAKE_SOURCE_DIR}/bench/atlas_measure.cc)
target_include_directories(atlas_measure PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src)
target_link_libraries(atlas_measure PRIVATE unfold_gltf unfold_solver unfold_warnings)
# ... and gives xatlas the closed meshes through this one (OBJ / OFF / PLY -> GLB).
add_executable(mesh_to_glb ${CMAKE_SOURCE_DIR}/bench/mesh_to_glb.cc)
target_link_libraries(mesh_to_glb PRIVATE unfold_io unfold_solver unfold_warnings)

# glTF samples through the atlas, with the Khronos validator (tools/node, see tests/gltf).
unfold_add_test(atlas_gltf_test SOURCES atlas_gltf_test.cc ${CMAKE_SOURCE_DIR}/tests/gltf/gltf_test_util.cc
                LIBS unfold_gltf unfold_solver)
target_include_directories(atlas_gltf_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src ${CMAKE_SOURCE_DIR}/tests/gltf)
target_compile_definitions(atlas_gltf_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_SOURCE_DIR}/tests/gltf")

# Repack (unfold/repack.h): spot's atlas scrambled and packed again, checked by atlas_check.h.
unfold_add_test(repack_test SOURCES repack_test.cc LIBS unfold_solver unfold_io)
unfold_add_test(repack_gltf_test SOURCES repack_gltf_test.cc ${CMAKE_SOURCE_DIR}/tests/gltf/gltf_test_util.cc
                LIBS unfold_gltf unfold_solver)
target_include_directories(repack_gltf_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src ${CMAKE_SOURCE_DIR}/tests/gltf)
target_compile_definitions(repack_gltf_test PRIVATE
  UNFOLD_NODE_MODULES="${UNFOLD_NODE_MODULES}"
  UNFOLD_GLTF_TEST_DIR="${CMAKE_SOURCE_DIR}/tests/gltf")

# The defects of the layouts in written files (unfold/layout_defects.h): tests/atlas and by hand.
add_executable(unfold_layout_check layout_check.cc)
target_link_libraries(unfold_layout_check PRIVATE unfold_gltf unfold_io unfold_solver unfold_warnings)

# Flips and overlaps counted on the files the CLI writes (every atlas mesh and glTF sample, OBJ,
# PLY, GLB with and without Draco), and the stats against them.
unfold_add_test(written_files_test SOURCES written_files_test.cc LIBS unfold_gltf unfold_io unfold_solver)
target_include_directories(written_files_test PRIVATE ${CMAKE_SOURCE_DIR}/tests)
if(UNFOLD_SANITIZE)
  target_compile_definitions(written_files_test PRIVATE UNFOLD_SANITIZE_BUILD)
endif()
add_dependencies(written_files_test unfold)
