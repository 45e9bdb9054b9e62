# The `unfold` command-line tool: mesh file in, mesh file with UVs out, stats JSON on stdout.
# One skeleton (pipeline.cc) and one file per input kind (*_input.cc).
add_executable(unfold
  main.cc
  args.cc
  options.cc
  pipeline.cc
  progress.cc
  report.cc
  mesh_input.cc
  gltf_input.cc
  voxel_input.cc
  repack_input.cc
)
find_package(Threads REQUIRED)
target_link_libraries(unfold PRIVATE unfold_gltf unfold_scene unfold_json unfold_io unfold_voxel unfold_uvimage unfold_solver unfold_platform
                      Threads::Threads unfold_warnings)
# Chart tasks solve side by side: a thread-safe BLAS (solver/platform).
unfold_link_thread_safe_blas(unfold)
target_compile_definitions(unfold PRIVATE UNFOLD_VERSION="${PROJECT_VERSION}")
# The assimp formats' decoder child runs from beside the executable (decode_sandbox.h).
if(TARGET unfold-decode)
  add_dependencies(unfold unfold-decode)
endif()
