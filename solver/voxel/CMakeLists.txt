# unfold_voxel: voxel volumes in (MagicaVoxel .vox, DGtal .vol) and the textured GLB of their
# surfel mesh out (PNG through unfold_uvimage). No Eigen, no threads.
add_library(unfold_voxel
  src/vox.cc
  src/vol.cc
  src/surfel_gltf.cc
  src/voxel_unwrap.cc
)
target_include_directories(unfold_voxel PUBLIC include PRIVATE src)
target_link_libraries(unfold_voxel
  PUBLIC unfold_solver unfold_uvimage unfold_warnings
  PRIVATE nlohmann_json::nlohmann_json)
