# unfold_uvimage: RGBA images and their PNG (zlib), and the picture of a UV layout (the islands or
# a distortion heat map, seams, flips, the unit square) from a layout or the OBJ text of a result.
# Shared by the CLI (--uv-png), the server (GET /v1/jobs/{id}/uv.png) and the voxel textures;
# also the texel rasteriser and gutter dilation of the bakers (raster.h), PNG/JPEG decoding with
# size limits (image_decode.h) and the re-sampling of textures onto new UVs (texture_bake.h).
# No Eigen, no JSON, no threads: the HTTP edge includes its headers.
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)   # image_decode.cc: PNG inputs (libpng-dev)
find_package(JPEG REQUIRED)  # image_decode.cc: JPEG inputs (libjpeg62-turbo-dev)
add_library(unfold_uvimage
  src/png.cc
  src/uv_layout.cc
  src/uv_image.cc
  src/raster.cc
  src/image_decode.cc
  src/texture_bake.cc
)
target_include_directories(unfold_uvimage PUBLIC include PRIVATE src)
target_link_libraries(unfold_uvimage
  PUBLIC unfold_solver unfold_warnings
  PRIVATE ZLIB::ZLIB PNG::PNG JPEG::JPEG)
