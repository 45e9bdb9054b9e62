// 8-bit RGBA PNG writer and reader (png.h), with zlib. Moved from unfold_voxel's surfel_gltf.cc
// unchanged, so that the voxel textures and the UV layout pictures share one encoder.
#include "unfold/uvimage/png.h"

#include <zlib.h>

#include <cstring>

namespace unfold::uvimage {
namespace {

void put_u32_be(std::string* s, std::uint32_t v) {
  for (int k = 3; k >= 0; --k) s->push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
std::uint32_t get_u32_be(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<std::uint8_t>(s[at + k]);
  return v;
}

void png_chunk(std::string* out, const char* type, const std::string& data) {
  put_u32_be(out, static_cast<std::uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out->append(body);
  put_u32_be(out, static_cast<std::uint32_t>(
                      crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
}

}  // namespace

std::string encode_png(const Image& image, ProgressTicker* ticker) {
  // Streamed row by row (the same bytes as one compress2 call at level 6): no copy of the
  // filtered image and no compressBound-sized buffer, each as large as the image itself, and a
  // tick per row.
  std::string z;
  z_stream zs{};
  deflateInit(&zs, 6);
  unsigned char chunk[1 << 16];
  auto pump = [&](const unsigned char* data, std::size_t n, int flush) {
    zs.next_in = const_cast<Bytef*>(data);
    zs.avail_in = static_cast<uInt>(n);
    do {
      zs.next_out = chunk;
      zs.avail_out = sizeof chunk;
      deflate(&zs, flush);
      z.append(reinterpret_cast<const char*>(chunk), sizeof chunk - zs.avail_out);
    } while (zs.avail_out == 0);
  };
  const unsigned char filter_none = 0;
  for (int y = 0; y < image.height; ++y) {
    if (ticker != nullptr && !ticker->tick()) break;
    pump(&filter_none, 1, Z_NO_FLUSH);
    pump(&image.rgba[static_cast<std::size_t>(y) * image.width * 4], static_cast<std::size_t>(image.width) * 4,
         Z_NO_FLUSH);
  }
  pump(nullptr, 0, Z_FINISH);
  deflateEnd(&zs);
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32_be(&ihdr, static_cast<std::uint32_t>(image.width));
  put_u32_be(&ihdr, static_cast<std::uint32_t>(image.height));
  ihdr += std::string("\x08\x06\x00\x00\x00", 5);  // 8 bits, RGBA, deflate, filter 0, no interlace
  png_chunk(&out, "IHDR", ihdr);
  png_chunk(&out, "IDAT", z);
  png_chunk(&out, "IEND", "");
  return out;
}

StatusOr<Image> decode_png(const std::string& bytes) {
  if (bytes.size() < 8 || bytes.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0)
    return InvalidMesh("png: no signature");
  Image img;
  std::string idat;
  std::size_t at = 8;
  while (at + 12 <= bytes.size()) {
    const std::uint32_t len = get_u32_be(bytes, at);
    if (len > bytes.size() - at - 12) return InvalidMesh("png: truncated chunk");
    const std::string type = bytes.substr(at + 4, 4);
    const std::string data = bytes.substr(at + 8, len);
    if (type == "IHDR") {
      if (len != 13) return InvalidMesh("png: bad IHDR");
      img.width = static_cast<int>(get_u32_be(data, 0));
      img.height = static_cast<int>(get_u32_be(data, 4));
      if (data.substr(8, 5) != std::string("\x08\x06\x00\x00\x00", 5))
        return Unsupported("png: only 8-bit RGBA, non-interlaced images are decoded");
      if (img.width <= 0 || img.height <= 0 || img.width > 16384 || img.height > 16384)
        return InvalidMesh("png: bad size");
    } else if (type == "IDAT") {
      idat += data;
    }
    at += 12 + len;
  }
  const std::size_t row = 1 + 4 * static_cast<std::size_t>(img.width);
  std::string raw(row * img.height, '\0');
  uLongf rlen = static_cast<uLongf>(raw.size());
  if (uncompress(reinterpret_cast<Bytef*>(&raw[0]), &rlen, reinterpret_cast<const Bytef*>(idat.data()),
                 static_cast<uLong>(idat.size())) != Z_OK ||
      rlen != raw.size())
    return InvalidMesh("png: bad image data");
  img.rgba.resize(static_cast<std::size_t>(img.width) * img.height * 4);
  for (int y = 0; y < img.height; ++y) {
    if (raw[y * row] != 0) return Unsupported("png: only filter 0 is decoded");
    std::memcpy(&img.rgba[static_cast<std::size_t>(y) * img.width * 4], &raw[y * row + 1], row - 1);
  }
  return img;
}

}  // namespace unfold::uvimage
