# The `unfold` command-line tool: mesh file in, mesh file with UVs out, stats JSON on stdout.
add_executable(unfold main.cc)
target_link_libraries(unfold PRIVATE unfold_gltf unfold_json unfold_io unfold_voxel unfold_solver unfold_warnings)
target_compile_definitions(unfold PRIVATE UNFOLD_VERSION="${PROJECT_VERSION}")
