# unfold_gltf: glTF 2.0 / GLB assets in and out (KHR_draco_mesh_compression in and out,
# EXT_meshopt_compression, KHR_mesh_quantization and sparse accessors in). Shared by the CLI and the server.
# tinygltf is compiled here, in one file (src/tinygltf_impl.cc), so that its heavy header stays
# out of every other translation unit; Draco is linked from Debian's libdraco.
find_package(PkgConfig REQUIRED)
pkg_check_modules(DRACO REQUIRED IMPORTED_TARGET draco)
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_package(meshoptimizer REQUIRED)

add_library(unfold_gltf
  src/tinygltf_impl.cc
  src/accessor.cc
  src/draco_codec.cc
  src/meshopt_codec.cc
  src/read.cc
  src/unwrap.cc
  src/repack.cc
  src/write.cc
  src/stored_layout.cc
  src/mesh_asset.cc
  src/bake.cc
  src/scene_asset.cc
)
target_include_directories(unfold_gltf PUBLIC include PRIVATE src ${TINYGLTF_INCLUDE_DIR})
target_link_libraries(unfold_gltf
  PUBLIC unfold_solver unfold_json unfold_scene nlohmann_json::nlohmann_json
  PRIVATE unfold_uvimage PkgConfig::DRACO meshoptimizer::meshoptimizer unfold_warnings)
if(UNFOLD_BUILD_FUZZERS)  # coverage for tests/gltf's libFuzzer target
  target_compile_options(unfold_gltf PRIVATE -fsanitize=fuzzer-no-link)
endif()
