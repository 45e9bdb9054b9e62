# unfold_io: OBJ / OFF / PLY / STL reading, OBJ / PLY writing. Depends only on the neutral mesh and Status
# headers (mesh, atlas, status) of unfold_solver; no Eigen, no JSON, no threads.
add_library(unfold_io
  src/atlas_io.cc
  src/mesh_io.cc
  src/obj.cc
  src/off.cc
  src/ply.cc
  src/stl.cc
  src/text_util.cc
)
target_include_directories(unfold_io PUBLIC include PRIVATE src)
target_link_libraries(unfold_io PUBLIC unfold_solver unfold_warnings)
if(UNFOLD_BUILD_FUZZERS)  # coverage and sanitizers for tests/io's libFuzzer target over the readers
  target_compile_options(unfold_io PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endif()
