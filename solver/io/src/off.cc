// OFF reader (OFF, COFF, NOFF, NCOFF, STOFF, nOFF with dimension 3; '#' comments anywhere), and
// binary OFF ("OFF BINARY": Geomview's big-endian layout and PMP's little-endian one).
#include <climits>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "io_internal.h"

namespace unfold::io::internal {
namespace {

std::string At(long line) { return "line " + std::to_string(line) + ": "; }

// A count from the header: a non-negative integer that fits in an int.
bool ParseCount(std::string_view token, std::int64_t* out) {
  return ParseInt64(token, out) && *out >= 0 && *out <= INT_MAX;
}

// ---- binary OFF ----

// One way a binary OFF body may be laid out. Geomview's: big-endian 32-bit counts, float
// coordinates, each face's index list followed by a colour count and that many floats. PMP's
// (pmp::write_off with use_binary): native (little-endian) 32-bit counts and indices, float or
// double coordinates, no colour count.
struct BinaryOffLayout {
  bool big_endian = false;
  int scalar_bytes = 4;
  bool face_colors = false;
};

class Words {
 public:
  Words(std::string_view data, bool big_endian) : data_(data), big_(big_endian) {}
  bool u32(std::uint32_t* out) {
    if (data_.size() - pos_ < 4) return false;
    unsigned char b[4];
    std::memcpy(b, data_.data() + pos_, 4);
    pos_ += 4;
    *out = big_ ? (std::uint32_t{b[0]} << 24 | std::uint32_t{b[1]} << 16 |
                   std::uint32_t{b[2]} << 8 | b[3])
                : (std::uint32_t{b[3]} << 24 | std::uint32_t{b[2]} << 16 |
                   std::uint32_t{b[1]} << 8 | b[0]);
    return true;
  }
  bool scalar(int bytes, double* out) {
    if (bytes == 4) {
      std::uint32_t w = 0;
      if (!u32(&w)) return false;
      float f = 0;
      std::memcpy(&f, &w, 4);
      *out = f;
      return true;
    }
    std::uint32_t hi = 0, lo = 0;
    if (!(big_ ? u32(&hi) && u32(&lo) : u32(&lo) && u32(&hi))) return false;
    const std::uint64_t w = std::uint64_t{hi} << 32 | lo;
    std::memcpy(out, &w, 8);
    return true;
  }
  std::size_t remaining() const { return data_.size() - pos_; }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  bool big_;
};

// The mesh when `body` reads as `layout` to its very end (trailing blanks allowed) with every
// count and index in range; else why not.
StatusOr<MeshFile> ReadBinaryOffAs(std::string_view body, const BinaryOffLayout& layout) {
  Words in(body, layout.big_endian);
  std::uint32_t nv = 0, nf = 0, ne = 0;
  if (!in.u32(&nv) || !in.u32(&nf) || !in.u32(&ne)) return MeshError("truncated counts");
  // Each vertex takes 3 scalars, each face at least 4 words: refuse counts the data cannot hold
  // before reserving anything.
  if (std::uint64_t{nv} * 3 * layout.scalar_bytes + std::uint64_t{nf} * 16 > in.remaining()) {
    return MeshError("the counts (" + std::to_string(nv) + " vertices, " + std::to_string(nf) +
                     " faces) need more bytes than follow");
  }
  if (nf == 0) return MeshError("no faces (the header says 0)");
  MeshFile file;
  file.format = MeshFormat::kOff;
  PolygonMesh& mesh = file.mesh;
  mesh.positions.reserve(nv);
  for (std::uint32_t v = 0; v < nv; ++v) {
    double c[3];
    for (double& x : c)
      if (!in.scalar(layout.scalar_bytes, &x)) return MeshError("truncated vertices");
    if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) {
      return MeshError("vertex " + std::to_string(v) + " has a non-finite coordinate");
    }
    mesh.positions.push_back({c[0], c[1], c[2]});
  }
  std::vector<int> face;
  for (std::uint32_t f = 0; f < nf; ++f) {
    std::uint32_t size = 0;
    if (!in.u32(&size))
      return MeshError("truncated: the data ends after " + std::to_string(f) + " faces");
    if (size < 3 || std::uint64_t{size} * 4 > in.remaining()) {
      return MeshError("face " + std::to_string(f) + " claims " + std::to_string(size) +
                       " vertices");
    }
    face.clear();
    for (std::uint32_t k = 0; k < size; ++k) {
      std::uint32_t index = 0;
      in.u32(&index);
      if (index >= nv) {
        return MeshError("face " + std::to_string(f) + ": vertex index " + std::to_string(index) +
                         " out of range (" + std::to_string(nv) + " vertices)");
      }
      face.push_back(static_cast<int>(index));
    }
    if (layout.face_colors) {
      std::uint32_t colors = 0;
      if (!in.u32(&colors) || colors > 4 || std::uint64_t{colors} * 4 > in.remaining()) {
        return MeshError("face " + std::to_string(f) + ": bad colour count");
      }
      for (std::uint32_t k = 0; k < colors; ++k) {
        double ignored = 0;
        in.scalar(4, &ignored);
      }
    }
    mesh.add_face(face);
  }
  const std::string_view rest = body.substr(body.size() - in.remaining());
  for (char c : rest)
    if (!IsBlank(c) && c != '\n' && c != '\0') {
      return MeshError(std::to_string(rest.size()) + " bytes after the last face");
    }
  return file;
}

// "OFF BINARY": the first layout that reads the whole body (Geomview's big-endian one first).
StatusOr<MeshFile> ReadBinaryOff(std::string_view body) {
  static constexpr BinaryOffLayout kLayouts[] = {
      {true, 4, true}, {false, 4, false}, {false, 8, false}, {false, 4, true}, {true, 4, false}};
  std::string why;
  for (const BinaryOffLayout& layout : kLayouts) {
    StatusOr<MeshFile> file = ReadBinaryOffAs(body, layout);
    if (file.ok()) return file;
    if (why.empty()) why = std::string(file.status().message());
  }
  return MeshError(
      "binary OFF: the data reads as neither Geomview's layout (big-endian, face "
      "colour counts) nor PMP's (little-endian, float or double coordinates): " +
      why);
}

}  // namespace

StatusOr<MeshFile> ReadOff(std::string_view data) {
  {
    // "[prefixes]OFF BINARY" on the first line: the rest is binary.
    const std::size_t bom = data.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;
    const std::size_t nl = data.find('\n', bom);
    std::string_view first =
        data.substr(bom, nl == std::string_view::npos ? data.size() - bom : nl - bom);
    std::string_view keyword = NextToken(&first);
    const std::string_view binary = NextToken(&first);
    bool four_d = false, n_dim = false;
    if (binary == "BINARY" && nl != std::string_view::npos &&
        OffKeyword(keyword, &four_d, &n_dim)) {
      if (four_d || n_dim || keyword != "OFF") {
        return Unsupported("line 1: binary " + std::string(keyword) +
                           " is not supported (only plain OFF BINARY)");
      }
      return ReadBinaryOff(data.substr(nl + 1));
    }
  }
  if (std::memchr(data.data(), '\0', data.size()) != nullptr) {
    const std::size_t at = static_cast<std::size_t>(
        static_cast<const char*>(std::memchr(data.data(), '\0', data.size())) - data.data());
    return MeshError("NUL byte at byte offset " + std::to_string(at) +
                     " in an OFF file (binary OFF is not supported)");
  }
  MeshFile file;
  file.format = MeshFormat::kOff;
  PolygonMesh& mesh = file.mesh;

  std::size_t start = data.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;
  TextCursor cur(data, start, 1, /*hash_comments=*/true);

  // Header keyword (optional in the wild: some files start with the counts).
  std::string_view token = cur.Token();
  const long header_line = cur.line();
  if (token.empty()) return MeshError("no OFF header (the file holds only blanks / comments)");
  std::int64_t counts[2] = {0, 0};
  int have = 0;
  bool four_d = false, n_dim = false;
  if (OffKeyword(token, &four_d, &n_dim)) {
    if (four_d) return Unsupported(At(header_line) + "4OFF (4-D vertices) is not supported");
    const std::string_view next = cur.TokenOnLine();
    if (next == "BINARY") {
      return MeshError(At(header_line) + "'BINARY' must be followed by a line break");
    }
    if (n_dim) {
      std::string_view dim = next.empty() ? cur.Token() : next;
      std::int64_t d = 0;
      if (!ParseInt64(dim, &d)) {
        return MeshError(At(cur.line()) + "nOFF dimension: non-numeric token " + Quote(dim));
      }
      if (d != 3) {
        return Unsupported(At(cur.line()) + "nOFF with dimension " + std::to_string(d) +
                           " is not supported (only 3)");
      }
    } else if (!next.empty()) {
      if (!ParseCount(next, &counts[0])) {
        return MeshError(At(header_line) + "bad vertex count " + Quote(next));
      }
      have = 1;
    }
  } else {
    std::int64_t value = 0;
    if (!ParseInt64(token, &value)) {
      return MeshError(At(header_line) + "expected an OFF header, found " + Quote(token));
    }
    if (!ParseCount(token, &counts[0])) {
      return MeshError(At(header_line) + "bad vertex count " + Quote(token));
    }
    have = 1;
  }
  for (; have < 2; ++have) {
    token = cur.Token();
    if (token.empty()) return MeshError(At(cur.line()) + "truncated OFF header (counts missing)");
    if (!ParseCount(token, &counts[have])) {
      return MeshError(At(cur.line()) + "bad " + (have == 0 ? "vertex" : "face") + " count " +
                       Quote(token));
    }
  }
  const long counts_line = cur.line();
  // Optional edge count on the same line; then the rest of the line.
  token = cur.TokenOnLine();
  if (!token.empty()) {
    std::int64_t edges = 0;
    if (!ParseInt64(token, &edges)) {
      return MeshError(At(counts_line) + "bad edge count " + Quote(token));
    }
  }
  cur.SkipLine();

  const std::int64_t nv = counts[0];
  const std::int64_t nf = counts[1];
  // Each vertex takes at least "0 0 0" plus a line break, each face at least "3 0 0 0".
  const std::uint64_t min_bytes =
      static_cast<std::uint64_t>(nv) * 6 + static_cast<std::uint64_t>(nf) * 7;
  if (min_bytes > cur.remaining() + 1) {
    return MeshError(At(counts_line) + "header claims " + std::to_string(nv) + " vertices and " +
                     std::to_string(nf) + " faces, but only " + std::to_string(cur.remaining()) +
                     " bytes follow (truncated file)");
  }
  mesh.positions.reserve(static_cast<std::size_t>(nv));
  mesh.face_offsets.reserve(static_cast<std::size_t>(nf) + 1);
  mesh.face_indices.reserve(static_cast<std::size_t>(nf) * 3);

  for (std::int64_t v = 0; v < nv; ++v) {
    cur.SkipBlanks(true);
    if (cur.AtEnd()) {
      return MeshError(At(cur.line()) + "truncated: the file ends after " + std::to_string(v) +
                       " of " + std::to_string(nv) + " vertices");
    }
    const long line = cur.line();
    double c[3];
    for (int k = 0; k < 3; ++k) {
      token = cur.TokenOnLine();
      if (token.empty()) {
        return MeshError(At(line) + "vertex " + std::to_string(v) + " has " + std::to_string(k) +
                         " coordinate(s), x y z needed");
      }
      if (!ParseDouble(token, &c[k])) {
        return MeshError(At(line) + "vertex " + std::to_string(v) + ": non-numeric token " +
                         Quote(token));
      }
    }
    if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) {
      return MeshError(At(line) + "vertex " + std::to_string(v) + " has a non-finite coordinate");
    }
    mesh.positions.push_back({c[0], c[1], c[2]});
    cur.SkipLine();  // normals, colours, texture coordinates
  }

  for (std::int64_t f = 0; f < nf; ++f) {
    token = cur.Token();
    const long line = cur.line();
    if (token.empty()) {
      return MeshError(At(line) + "truncated: the file ends after " + std::to_string(f) + " of " +
                       std::to_string(nf) + " faces");
    }
    std::int64_t size = 0;
    if (!ParseInt64(token, &size)) {
      return MeshError(At(line) + "face " + std::to_string(f) + ": non-numeric vertex count " +
                       Quote(token));
    }
    if (size < 3) {
      return MeshError(At(line) + "face " + std::to_string(f) + " has " + std::to_string(size) +
                       " vertices (at least 3 needed)");
    }
    // Each index needs at least two bytes; refuse sizes the rest of the file cannot hold.
    if (static_cast<std::uint64_t>(size) > cur.remaining() / 2 + 1 ||
        mesh.face_indices.size() + static_cast<std::size_t>(size) >
            static_cast<std::size_t>(INT_MAX)) {
      return MeshError(At(line) + "face " + std::to_string(f) + " claims " + std::to_string(size) +
                       " vertices, more than the file holds (truncated?)");
    }
    for (std::int64_t k = 0; k < size; ++k) {
      token = cur.Token();  // faces may wrap over several lines
      if (token.empty()) {
        return MeshError(At(cur.line()) + "truncated: face " + std::to_string(f) + " ends after " +
                         std::to_string(k) + " of " + std::to_string(size) + " indices");
      }
      std::int64_t index = 0;
      if (!ParseInt64(token, &index)) {
        return MeshError(At(cur.line()) + "face " + std::to_string(f) +
                         ": non-numeric vertex index " + Quote(token));
      }
      if (index < 0 || index >= nv) {
        return MeshError(At(cur.line()) + "face " + std::to_string(f) + ": vertex index " +
                         std::to_string(index) + " out of range (the file has " +
                         std::to_string(nv) + " vertices)");
      }
      mesh.face_indices.push_back(static_cast<int>(index));
    }
    mesh.face_offsets.push_back(static_cast<int>(mesh.face_indices.size()));
    cur.SkipLine();  // face colour
  }
  if (nf == 0) return MeshError(At(counts_line) + "no faces (the header says 0)");
  return file;
}

}  // namespace unfold::io::internal
