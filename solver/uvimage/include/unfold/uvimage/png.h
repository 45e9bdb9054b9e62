// An RGBA image and its 8-bit RGBA PNG encoding (zlib). Shared by the voxel textures
// (unfold/voxel/surfel_gltf.h) and the UV layout pictures (unfold/uvimage/uv_image.h).
// No Eigen: the HTTP edge includes it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "unfold/parameterize.h"
#include "unfold/status.h"

namespace unfold::uvimage {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4, rows top to bottom
};

// 8-bit RGBA PNG (zlib-compressed at level 6, filter 0 on every row), and its decoder for exactly
// that kind of file (used by the tests to read an image back).
// Both are cut short (the result then means nothing) once `ticker`, ticked per texel row, says
// stop: the caller checks ticker->cancelled().
std::string encode_png(const Image& image, ProgressTicker* ticker = nullptr);
StatusOr<Image> decode_png(const std::string& bytes);

}  // namespace unfold::uvimage
