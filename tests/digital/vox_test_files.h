// Writers of small test volumes: MagicaVoxel .vox chunks (as the format documents them) and
// DGtal .vol files.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "unfold/digital.h"

namespace unfold::voxel {

// ---- a small .vox writer (the format as documented by MagicaVoxel) ----

inline void put_i32(std::string* s, std::int32_t v) {
  for (int k = 0; k < 4; ++k) s->push_back(static_cast<char>((static_cast<std::uint32_t>(v) >> (8 * k)) & 0xff));
}
inline std::string chunk(const std::string& id, const std::string& content, const std::string& children = "") {
  std::string s = id;
  put_i32(&s, static_cast<std::int32_t>(content.size()));
  put_i32(&s, static_cast<std::int32_t>(children.size()));
  return s + content + children;
}
inline std::string vox_string(const std::string& v) {
  std::string s;
  put_i32(&s, static_cast<std::int32_t>(v.size()));
  return s + v;
}
inline std::string dict(const std::vector<std::pair<std::string, std::string>>& kv) {
  std::string s;
  put_i32(&s, static_cast<std::int32_t>(kv.size()));
  for (const auto& [k, v] : kv) s += vox_string(k) + vox_string(v);
  return s;
}
inline std::string size_chunk(int x, int y, int z) {
  std::string s;
  put_i32(&s, x);
  put_i32(&s, y);
  put_i32(&s, z);
  return chunk("SIZE", s);
}
inline std::string xyzi_chunk(const std::vector<std::array<int, 4>>& voxels) {
  std::string s;
  put_i32(&s, static_cast<std::int32_t>(voxels.size()));
  for (const auto& v : voxels)
    for (int c : v) s.push_back(static_cast<char>(c));
  return chunk("XYZI", s);
}
inline std::string vox_file(const std::string& children) {
  std::string s = "VOX ";
  put_i32(&s, 150);
  return s + chunk("MAIN", "", children);
}

// One model holding `v` (values = palette indices), with an RGBA chunk when `palette` is set.
inline std::string vox_of_volume(const digital::VoxelVolume& v, bool palette) {
  std::vector<std::array<int, 4>> voxels;
  for (int z = 0; z < v.size[2]; ++z)
    for (int y = 0; y < v.size[1]; ++y)
      for (int x = 0; x < v.size[0]; ++x)
        if (v.filled(x, y, z)) voxels.push_back({x, y, z, v.at(x, y, z)});
  std::string c = size_chunk(v.size[0], v.size[1], v.size[2]) + xyzi_chunk(voxels);
  if (palette) {
    std::string rgba;
    for (int i = 0; i < 256; ++i)
      rgba += std::string{static_cast<char>(40 * (i % 6)), static_cast<char>(255 - 30 * (i % 8)), static_cast<char>(i), static_cast<char>(255)};
    c += chunk("RGBA", rgba);
  }
  return vox_file(c);
}

inline std::string vol_file(const digital::VoxelVolume& v, const std::string& extra_header = "") {
  std::string s = "Center-X: " + std::to_string(v.size[0] / 2) + "\nCenter-Y: " + std::to_string(v.size[1] / 2) +
                  "\nCenter-Z: " + std::to_string(v.size[2] / 2) + "\nX: " + std::to_string(v.size[0]) +
                  "\nY: " + std::to_string(v.size[1]) + "\nZ: " + std::to_string(v.size[2]) +
                  "\nVoxel-Size: 1 1 1\nAlpha-Color: 0\nVoxel-Endian: 0\nInt-Endian: 0123\nVersion: 2\n" +
                  extra_header + ".\n";
  for (auto b : v.values) s.push_back(static_cast<char>(b ? 255 : 0));
  return s;
}

}  // namespace unfold::voxel
