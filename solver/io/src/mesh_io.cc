// Public entry points: format names, sniffing, file access, dispatch to the per-format code.
#include "unfold/io/mesh_io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "io_internal.h"

namespace unfold::io {
namespace {

char Lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (Lower(a[i]) != Lower(b[i])) return false;
  }
  return true;
}

std::optional<MeshFormat> FormatFromExtension(std::string_view ext) {
  if (EqualsIgnoreCase(ext, "obj")) return MeshFormat::kObj;
  if (EqualsIgnoreCase(ext, "off")) return MeshFormat::kOff;
  if (EqualsIgnoreCase(ext, "ply")) return MeshFormat::kPly;
  if (EqualsIgnoreCase(ext, "stl")) return MeshFormat::kStl;
  return std::nullopt;
}

// Extension of the last path component, without the dot ("" when none).
std::string_view Extension(std::string_view path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::string_view base = slash == std::string_view::npos ? path : path.substr(slash + 1);
  const std::size_t dot = base.rfind('.');
  if (dot == std::string_view::npos) return {};
  return base.substr(dot + 1);
}

// "[ST][C][N][4][n]OFF".
bool IsOffKeyword(std::string_view token, bool* four_d, bool* n_dim) {
  std::string_view t = token;
  auto take = [&t](std::string_view prefix) {
    if (t.substr(0, prefix.size()) == prefix) {
      t.remove_prefix(prefix.size());
      return true;
    }
    return false;
  };
  // Geomview orders the prefixes ST, C, N; files in the wild also write NCOFF etc.
  bool st = false, c = false, nrm = false;
  for (bool progress = true; progress;) {
    progress = false;
    if (!st && take("ST")) progress = st = true;
    if (!c && take("C")) progress = c = true;
    if (!nrm && take("N")) progress = nrm = true;
  }
  const bool four = take("4");
  const bool n = take("n");
  if (t != "OFF") return false;
  if (four_d) *four_d = four;
  if (n_dim) *n_dim = n;
  return true;
}

bool IsObjKeyword(std::string_view token) {
  static constexpr const char* kKeywords[] = {
      "v", "vt",     "vn",     "vp",     "f",      "fo",     "l",   "p",    "g",     "o",
      "s", "mtllib", "usemtl", "usemap", "maplib", "cstype", "deg", "curv", "curv2", "surf"};
  for (const char* k : kKeywords) {
    if (token == k) return true;
  }
  return false;
}

// OFF and STL have no texture coordinates to write.
Status CanStoreTexcoords(MeshFormat format) {
  switch (format) {
    case MeshFormat::kOff:
      return InvalidArgument("OFF cannot store texture coordinates");
    case MeshFormat::kStl:
      return InvalidArgument("STL cannot store texture coordinates");
    case MeshFormat::kObj:
    case MeshFormat::kPly:
      break;
  }
  return Status::Ok();
}

std::string Prefixed(const std::string& prefix, const Status& status) {
  return prefix + ": " + status.message();
}

}  // namespace

const char* MeshFormatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::kObj:
      return "obj";
    case MeshFormat::kOff:
      return "off";
    case MeshFormat::kPly:
      return "ply";
    case MeshFormat::kStl:
      return "stl";
  }
  return "unknown";
}

std::optional<MeshFormat> MeshFormatFromName(std::string_view name) {
  if (name.empty()) return std::nullopt;
  if (name.front() == '.') name.remove_prefix(1);
  if (auto format = FormatFromExtension(name)) return format;
  return FormatFromExtension(Extension(name));
}

std::optional<MeshFormat> SniffMeshFormat(std::string_view bytes) {
  if (internal::BinaryStlCount(bytes)) return MeshFormat::kStl;
  if (bytes.substr(0, 3) == "ply" && bytes.size() > 3 && (bytes[3] == '\n' || bytes[3] == '\r')) {
    return MeshFormat::kPly;
  }
  if (internal::LooksLikeAsciiStl(bytes)) return MeshFormat::kStl;
  std::string_view rest = bytes;
  if (rest.substr(0, 3) == "\xEF\xBB\xBF") rest.remove_prefix(3);
  // Skip blank and comment lines; look at the first token of the first statement.
  while (!rest.empty()) {
    std::size_t i = 0;
    while (i < rest.size() && (internal::IsBlank(rest[i]) || rest[i] == '\n')) ++i;
    rest.remove_prefix(i);
    if (rest.empty()) break;
    if (rest[0] == '#') {
      const std::size_t nl = rest.find('\n');
      if (nl == std::string_view::npos) return std::nullopt;
      rest.remove_prefix(nl + 1);
      continue;
    }
    std::size_t j = 0;
    while (j < rest.size() && !internal::IsBlank(rest[j]) && rest[j] != '\n' && rest[j] != '#') ++j;
    const std::string_view token = rest.substr(0, j);
    if (IsOffKeyword(token, nullptr, nullptr)) return MeshFormat::kOff;
    if (IsObjKeyword(token)) return MeshFormat::kObj;
    return std::nullopt;
  }
  return std::nullopt;
}

namespace internal {
// Shared with off.cc.
bool OffKeyword(std::string_view token, bool* four_d, bool* n_dim) {
  return IsOffKeyword(token, four_d, n_dim);
}
}  // namespace internal

StatusOr<MeshFile> read_mesh_bytes(const std::string& bytes, const std::string& hint) {
  if (bytes.empty()) return InvalidMesh("empty input (0 bytes)");
  std::optional<MeshFormat> format = MeshFormatFromName(hint);
  if (!format) format = SniffMeshFormat(bytes);
  if (!format) {
    std::string what = "unknown mesh format: content is not OBJ, OFF, PLY or STL";
    if (!hint.empty()) what += " and " + internal::Quote(hint) + " names no known format";
    what += " (starts with " + internal::Quote(std::string_view(bytes).substr(0, 16)) + ")";
    return InvalidMesh(what);
  }
  switch (*format) {
    case MeshFormat::kObj:
      return internal::ReadObj(bytes);
    case MeshFormat::kOff:
      return internal::ReadOff(bytes);
    case MeshFormat::kPly:
      return internal::ReadPly(bytes);
    case MeshFormat::kStl:
      return internal::ReadStl(bytes);
  }
  return InvalidMesh("unknown mesh format");
}

StatusOr<MeshFile> read_mesh_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return IoError("cannot open '" + path + "': " + std::strerror(errno));
  std::string bytes;
  std::vector<char> buf(1 << 16);  // on the heap: callers may run on small thread stacks
  while (true) {
    const std::size_t got = std::fread(buf.data(), 1, buf.size(), f);
    bytes.append(buf.data(), got);
    if (got < buf.size()) break;
  }
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) return IoError("cannot read '" + path + "': " + std::strerror(err));
  StatusOr<MeshFile> result = read_mesh_bytes(bytes, path);
  if (!result.ok()) return Status(result.status().code(), Prefixed(path, result.status()));
  return result;
}

StatusOr<std::string> encode_mesh(const MeshFile& source, const std::vector<Vec2d>& uv,
                                  MeshFormat format) {
  if (Status s = CanStoreTexcoords(format); !s.ok()) return s;
  const PolygonMesh& mesh = source.mesh;
  const std::size_t nv = mesh.num_vertices();
  if (uv.size() != nv) {
    return InvalidArgument("uv has " + std::to_string(uv.size()) + " entries, mesh has " +
                           std::to_string(nv) + " vertices");
  }
  if (mesh.face_offsets.empty() || mesh.face_offsets.front() != 0 ||
      static_cast<std::size_t>(mesh.face_offsets.back()) != mesh.face_indices.size()) {
    return InvalidArgument("mesh face_offsets do not match face_indices");
  }
  for (std::size_t f = 0; f + 1 < mesh.face_offsets.size(); ++f) {
    if (mesh.face_offsets[f + 1] < mesh.face_offsets[f]) {
      return InvalidArgument("mesh face_offsets decrease at face " + std::to_string(f));
    }
  }
  for (std::size_t i = 0; i < mesh.face_indices.size(); ++i) {
    const int v = mesh.face_indices[i];
    if (v < 0 || static_cast<std::size_t>(v) >= nv) {
      return InvalidArgument("mesh face index " + std::to_string(v) + " out of range (" +
                             std::to_string(nv) + " vertices)");
    }
  }
  for (std::size_t i = 0; i < nv; ++i) {
    if (!std::isfinite(uv[i][0]) || !std::isfinite(uv[i][1])) {
      return InvalidArgument("uv of vertex " + std::to_string(i) + " is not finite");
    }
    const Vec3d& p = mesh.positions[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      return InvalidArgument("vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
  switch (format) {
    case MeshFormat::kObj:
      return internal::EncodeObj(source, uv);
    case MeshFormat::kPly:
      return internal::EncodePly(source, uv);
    case MeshFormat::kOff:
    case MeshFormat::kStl:
      break;
  }
  return CanStoreTexcoords(format);
}

namespace {

Status write_bytes(const std::string& bytes, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return IoError("cannot create '" + path + "': " + std::strerror(errno));
  const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int err = errno;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) {
    return IoError("cannot write '" + path + "': " + std::strerror(wrote ? errno : err));
  }
  return Status::Ok();
}

}  // namespace

Status write_mesh_file(const MeshFile& source, const std::vector<Vec2d>& uv,
                       const std::string& path) {
  const std::optional<MeshFormat> format = FormatFromExtension(Extension(path));
  if (!format) {
    return InvalidArgument("cannot tell the output format from '" + path +
                           "': use a .obj or .ply extension");
  }
  StatusOr<std::string> encoded = encode_mesh(source, uv, *format);
  if (!encoded.ok()) return encoded.status();
  return write_bytes(*encoded, path);
}

StatusOr<std::string> encode_mesh_wedges(const MeshFile& source, const std::vector<Vec2d>& uv,
                                         const std::vector<int>& uv_vertex,
                                         const std::vector<int>& corner_uv, MeshFormat format) {
  if (Status s = CanStoreTexcoords(format); !s.ok()) return s;
  const PolygonMesh& mesh = source.mesh;
  const std::size_t nv = mesh.num_vertices();
  if (uv_vertex.size() != uv.size()) {
    return InvalidArgument("uv_vertex has " + std::to_string(uv_vertex.size()) + " entries, uv has " +
                           std::to_string(uv.size()));
  }
  if (corner_uv.size() != mesh.face_indices.size()) {
    return InvalidArgument("corner_uv has " + std::to_string(corner_uv.size()) + " entries, the mesh has " +
                           std::to_string(mesh.face_indices.size()) + " face corners");
  }
  for (std::size_t i = 0; i < uv.size(); ++i) {
    if (!std::isfinite(uv[i][0]) || !std::isfinite(uv[i][1])) {
      return InvalidArgument("uv " + std::to_string(i) + " is not finite");
    }
    if (uv_vertex[i] < 0 || static_cast<std::size_t>(uv_vertex[i]) >= nv) {
      return InvalidArgument("uv_vertex " + std::to_string(i) + " out of range");
    }
  }
  for (std::size_t c = 0; c < corner_uv.size(); ++c) {
    if (corner_uv[c] < 0 || static_cast<std::size_t>(corner_uv[c]) >= uv.size()) {
      return InvalidArgument("corner_uv " + std::to_string(c) + " out of range");
    }
  }
  if (format == MeshFormat::kObj) {
    // Same checks as the per-vertex writer, with a placeholder UV per vertex.
    StatusOr<std::string> checked = encode_mesh(source, std::vector<Vec2d>(nv, Vec2d{0, 0}), format);
    if (!checked.ok()) return checked.status();
    return internal::EncodeObj(source, uv, &corner_uv);
  }
  MeshFile split = source;
  split.mesh.positions.resize(uv.size());
  for (std::size_t i = 0; i < uv.size(); ++i) split.mesh.positions[i] = mesh.positions[uv_vertex[i]];
  split.mesh.face_indices = corner_uv;
  for (PlyProperty& prop : split.ply.extra_vertex_properties) {
    if (prop.values.size() != nv) continue;
    std::vector<double> values(uv.size());
    for (std::size_t i = 0; i < uv.size(); ++i) values[i] = prop.values[uv_vertex[i]];
    prop.values = std::move(values);
  }
  split.obj = ObjSource{};
  return encode_mesh(split, uv, format);
}

Status write_mesh_file_wedges(const MeshFile& source, const std::vector<Vec2d>& uv,
                              const std::vector<int>& uv_vertex, const std::vector<int>& corner_uv,
                              const std::string& path) {
  const std::optional<MeshFormat> format = FormatFromExtension(Extension(path));
  if (!format) {
    return InvalidArgument("cannot tell the output format from '" + path +
                           "': use a .obj or .ply extension");
  }
  StatusOr<std::string> encoded = encode_mesh_wedges(source, uv, uv_vertex, corner_uv, *format);
  if (!encoded.ok()) return encoded.status();
  return write_bytes(*encoded, path);
}

}  // namespace unfold::io
