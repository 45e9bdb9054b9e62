// DGtal / simplevol .vol reader, written from the format's description: "Key: value" header
// lines, a "." line, then the raw voxel bytes (x fastest, then y, then z).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "unfold/voxel/voxel_io.h"

namespace unfold::voxel {
namespace {

Status bad(const std::string& what) { return InvalidMesh("vol: " + what); }

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

bool parse_int(const std::string& s, long long lo, long long hi, long long* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || v < lo || v > hi) return false;
  *out = v;
  return true;
}

}  // namespace

StatusOr<VoxelModel> read_vol(const std::string& bytes, const ReadLimits& limits) {
  if (bytes.size() > limits.max_file_bytes) return Unsupported("vol: file larger than the limit");
  std::map<std::string, std::string> header;
  std::size_t pos = 0;
  bool ended = false;
  int line_no = 0;
  while (pos < bytes.size() && line_no < 1000) {
    const std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string::npos) break;
    const std::string line = trim(bytes.substr(pos, nl - pos));
    pos = nl + 1;
    ++line_no;
    if (line == ".") {
      ended = true;
      break;
    }
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos || colon == 0)
      return bad("header line " + std::to_string(line_no) + " is not 'Key: value'");
    header[trim(line.substr(0, colon))] = trim(line.substr(colon + 1));
  }
  if (!ended) return bad("no '.' line ending the header (truncated or not a .vol file)");

  long long dims[3] = {0, 0, 0};
  const char* names[3] = {"X", "Y", "Z"};
  for (int k = 0; k < 3; ++k) {
    auto it = header.find(names[k]);
    if (it == header.end()) return bad(std::string("header has no ") + names[k] + ": line");
    if (!parse_int(it->second, 1, 1 << 20, &dims[k]))
      return bad(std::string(names[k]) + ": '" + it->second + "' is not an integer in [1, 1048576]");
  }
  if (auto it = header.find("Version"); it != header.end() && it->second != "2")
    return Unsupported("vol: Version " + it->second + " (only version 2, one byte per voxel, is read)");
  long long alpha = 0;
  if (auto it = header.find("Alpha-Color"); it != header.end() && !parse_int(it->second, 0, 255, &alpha))
    return bad("Alpha-Color: '" + it->second + "' is not an integer in [0, 255]");
  double voxel_size = 1;
  if (auto it = header.find("Voxel-Size"); it != header.end()) {
    std::istringstream in(it->second);
    double s[3];
    int n = 0;
    while (n < 3 && in >> s[n]) ++n;
    if (n != 1 && n != 3) return bad("Voxel-Size: '" + it->second + "' is not 1 or 3 numbers");
    for (int k = 0; k < n; ++k)
      if (!(s[k] > 0) || !std::isfinite(s[k])) return bad("Voxel-Size: must be positive");
    if (n == 3 && (s[1] != s[0] || s[2] != s[0]))
      return Unsupported("vol: anisotropic Voxel-Size '" + it->second + "' (surfels must be squares)");
    voxel_size = s[0];
  }
  const std::size_t cells = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  if (cells > limits.max_voxels) return Unsupported("vol: " + std::to_string(cells) + " voxels exceed the limit");
  if (bytes.size() - pos < cells)
    return bad("truncated: " + std::to_string(cells) + " voxel bytes expected after the header, " +
               std::to_string(bytes.size() - pos) + " found");

  VoxelModel out;
  digital::VoxelVolume& vol = out.volume;
  vol.size = {static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2])};
  vol.voxel_size = voxel_size;
  vol.values.resize(cells);
  std::size_t filled = 0;
  for (std::size_t k = 0; k < cells; ++k) {
    const auto v = static_cast<std::uint8_t>(bytes[pos + k]);
    vol.values[k] = v == alpha ? 0 : std::max<std::uint8_t>(v, 1);  // value 0 is an object voxel when Alpha-Color != 0
    filled += v != alpha;
  }
  for (int i = 0; i < 256; ++i) out.palette[i] = {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i), 255};
  out.models = 1;
  if (filled == 0) return bad("no object voxel (every value equals Alpha-Color " + std::to_string(alpha) + ")");
  if (bytes.size() - pos > cells) out.notes.push_back("vol: " + std::to_string(bytes.size() - pos - cells) + " bytes after the voxels ignored");
  return out;
}

bool is_voxel_path(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".vox" || ext == ".vol";
}

StatusOr<VoxelModel> read_voxel_file(const std::string& path, const ReadLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) return IoError(path + ": read error");
  const std::string bytes = buf.str();
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  StatusOr<VoxelModel> m = ext == ".vol" ? read_vol(bytes, limits) : read_vox(bytes, limits);
  if (!m.ok()) return Status(m.status().code(), path + ": " + m.status().message());
  return m;
}

}  // namespace unfold::voxel
