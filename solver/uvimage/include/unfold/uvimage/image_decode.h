// Decoding of glTF's two core image types, PNG (libpng) and JPEG (libjpeg-turbo), into 8-bit
// RGBA, for inputs a server receives from anyone: the dimensions are read from the header and
// checked against the limits BEFORE any pixel buffer is allocated, and every decoder error
// (truncated data, bad CRC, corrupt Huffman tables, ...) comes back as a Status, never a crash or
// an exit. Grey, palette, 16-bit and alpha-less images are expanded to RGBA8 (16-bit channels
// keep their high byte). No Eigen, no JSON.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "unfold/status.h"
#include "unfold/uvimage/png.h"

namespace unfold::uvimage {

struct DecodeLimits {
  int max_side = 8192;                             // width and height, texels
  std::size_t max_bytes = std::size_t{256} << 20;  // width * height * 4 of the RGBA result
};

enum class ImageFormat { kUnknown, kPng, kJpeg };
// From the first bytes (the PNG signature, JPEG's FF D8 FF).
ImageFormat sniff_image_format(std::string_view bytes);

// kInvalidMesh naming the defect ("PNG: ...", "JPEG: ...") for corrupt data or dimensions over
// the limits; kUnsupported for a format other than PNG and JPEG.
StatusOr<Image> decode_image(std::string_view bytes, const DecodeLimits& limits = {});

}  // namespace unfold::uvimage
