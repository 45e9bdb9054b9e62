// PNG (libpng) and JPEG (libjpeg-turbo) decoding with the size checked before allocation
// (image_decode.h). Both libraries report fatal errors through longjmp: the setjmp frames below
// hold no C++ objects with destructors that the jump would skip (buffers are allocated before
// setjmp, or owned by the library and freed in its destroy call).
#include "unfold/uvimage/image_decode.h"

#include <jpeglib.h>
#include <png.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>

namespace unfold::uvimage {
namespace {

Status check_size(const char* what, std::uint64_t w, std::uint64_t h, const DecodeLimits& limits) {
  if (w == 0 || h == 0) return InvalidMesh(std::string(what) + ": zero width or height");
  if (w > std::uint64_t(limits.max_side) || h > std::uint64_t(limits.max_side) ||
      w * h * 4 > limits.max_bytes) {
    return InvalidMesh(std::string(what) + ": " + std::to_string(w) + " x " + std::to_string(h) +
                       " texels exceeds the limit (" + std::to_string(limits.max_side) +
                       " per side, " + std::to_string(limits.max_bytes >> 20) + " MiB decoded)");
  }
  return Status::Ok();
}

// ---- PNG ----

struct PngReader {
  std::string_view data;
  std::size_t at = 0;
  char message[200] = {0};
};

void png_read(png_structp png, png_bytep out, png_size_t n) {
  auto* r = static_cast<PngReader*>(png_get_io_ptr(png));
  if (n > r->data.size() - r->at) {
    std::snprintf(r->message, sizeof r->message, "truncated data");
    png_longjmp(png, 1);
  }
  std::memcpy(out, r->data.data() + r->at, n);
  r->at += n;
}

void png_error_fn(png_structp png, png_const_charp msg) {
  auto* r = static_cast<PngReader*>(png_get_error_ptr(png));
  std::snprintf(r->message, sizeof r->message, "%s", msg);
  png_longjmp(png, 1);
}
void png_warning_fn(png_structp, png_const_charp) {}

Status decode_png_impl(std::string_view bytes, const DecodeLimits& limits, Image* out) {
  // IHDR is the first chunk (PNG 11.2.2): its width and height are checked before libpng reads
  // anything else.
  if (bytes.size() >= 24 && bytes.substr(12, 4) == "IHDR") {
    auto be32 = [&](std::size_t at) {
      std::uint32_t v = 0;
      for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(bytes[at + k]);
      return v;
    };
    if (Status s = check_size("PNG", be32(16), be32(20), limits); !s.ok()) return s;
  }
  PngReader reader;
  reader.data = bytes;
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &reader, png_error_fn, png_warning_fn);
  if (png == nullptr) return InvalidMesh("PNG: cannot create the decoder");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return InvalidMesh("PNG: cannot create the decoder");
  }
  // Header first: no pixel memory until the size is known to be within the limits.
  png_uint_32 w = 0, h = 0;
  volatile int stage = 0;  // 0: header, 1: pixels (volatile: read after longjmp)
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return InvalidMesh(std::string("PNG: ") + (stage == 0 ? "bad header: " : "corrupt data: ") +
                       reader.message);
  }
  // libpng's own dimension limit off (PNG allows 2^31 - 1): check_size below names the limit.
  png_set_user_limits(png, 0x7fffffffu, 0x7fffffffu);
  png_set_chunk_malloc_max(png, 8u << 20);  // ancillary chunks (iCCP, text, ...)
  png_set_read_fn(png, &reader, png_read);
  png_read_info(png, info);
  w = png_get_image_width(png, info);
  h = png_get_image_height(png, info);
  if (Status s = check_size("PNG", w, h, limits); !s.ok()) {
    png_destroy_read_struct(&png, &info, nullptr);
    return s;
  }
  stage = 1;
  const int color = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (depth == 16) png_set_strip_16(png);
  if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  png_set_filler(png, 0xff, PNG_FILLER_AFTER);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != std::size_t{w} * 4) png_error(png, "unexpected row size");
  out->width = static_cast<int>(w);
  out->height = static_cast<int>(h);
  out->rgba.assign(std::size_t{w} * h * 4, 0);
  rows.resize(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = out->rgba.data() + std::size_t{y} * w * 4;
  png_read_image(png, rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  return Status::Ok();
}

// ---- JPEG ----

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {0};
};

void jpeg_error_exit(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}
void jpeg_silent(j_common_ptr, int) {}

Status decode_jpeg_impl(std::string_view bytes, const DecodeLimits& limits, Image* out) {
  jpeg_decompress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_error_exit;
  err.mgr.emit_message = jpeg_silent;
  volatile int stage = 0;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return InvalidMesh(std::string("JPEG: ") + (stage == 0 ? "bad header: " : "corrupt data: ") +
                       err.message);
  }
  jpeg_create_decompress(&cinfo);
  // The decoder's own buffers (a progressive image's coefficients: 2 bytes per sample) within
  // twice the RGBA budget; over it libjpeg fails cleanly ("backing store not supported").
  cinfo.mem->max_memory_to_use = static_cast<long>(std::min<std::size_t>(2 * limits.max_bytes, 1UL << 30));
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()),
               static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&cinfo, TRUE);
  if (Status s = check_size("JPEG", cinfo.image_width, cinfo.image_height, limits); !s.ok()) {
    jpeg_destroy_decompress(&cinfo);
    return s;
  }
  stage = 1;
  cinfo.out_color_space = JCS_EXT_RGBA;
  jpeg_start_decompress(&cinfo);
  const int w = static_cast<int>(cinfo.output_width), h = static_cast<int>(cinfo.output_height);
  if (cinfo.output_components != 4) {
    jpeg_destroy_decompress(&cinfo);
    return InvalidMesh("JPEG: cannot convert to RGBA");
  }
  out->width = w;
  out->height = h;
  out->rgba.assign(std::size_t(w) * h * 4, 0);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out->rgba.data() + std::size_t(cinfo.output_scanline) * w * 4;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return Status::Ok();
}

}  // namespace

ImageFormat sniff_image_format(std::string_view b) {
  if (b.size() >= 8 && std::memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return ImageFormat::kPng;
  if (b.size() >= 3 && static_cast<unsigned char>(b[0]) == 0xFF &&
      static_cast<unsigned char>(b[1]) == 0xD8 && static_cast<unsigned char>(b[2]) == 0xFF) {
    return ImageFormat::kJpeg;
  }
  return ImageFormat::kUnknown;
}

StatusOr<Image> decode_image(std::string_view bytes, const DecodeLimits& limits) {
  Image image;
  Status s;
  switch (sniff_image_format(bytes)) {
    case ImageFormat::kPng:
      s = decode_png_impl(bytes, limits, &image);
      break;
    case ImageFormat::kJpeg:
      s = decode_jpeg_impl(bytes, limits, &image);
      break;
    default:
      return Unsupported("image: neither PNG nor JPEG (glTF's core image types)");
  }
  if (!s.ok()) return s;
  return image;
}

}  // namespace unfold::uvimage
