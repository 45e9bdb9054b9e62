# unfold_uvimage: RGBA images and their PNG (zlib), and the picture of a UV layout (the islands or
# a distortion heat map, seams, flips, the unit square) from a layout or the OBJ text of a result.
# Shared by the CLI (--uv-png), the server (GET /v1/jobs/{id}/uv.png) and the voxel textures.
# No Eigen, no JSON, no threads: the HTTP edge includes its headers.
find_package(ZLIB REQUIRED)
add_library(unfold_uvimage
  src/png.cc
  src/uv_layout.cc
  src/uv_image.cc
)
target_include_directories(unfold_uvimage PUBLIC include PRIVATE src)
target_link_libraries(unfold_uvimage
  PUBLIC unfold_solver unfold_warnings
  PRIVATE ZLIB::ZLIB)
