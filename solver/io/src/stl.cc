// STL reader, binary and ASCII. STL repeats every corner of every triangle and carries no
// connectivity: corners are welded by exact position (float bits, -0 = +0) into shared vertices,
// in order of first appearance, so that the parameterization sees one surface. A triangle whose
// corners weld into fewer than three vertices (zero area, no orientation) is dropped; the facet
// normals are ignored (the winding decides the orientation, as every STL consumer does).
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <unordered_map>

#include "io_internal.h"

namespace unfold::io::internal {
namespace {

std::string At(long line) { return "line " + std::to_string(line) + ": "; }

// Welds corners by position into mesh.positions; drops collapsed triangles.
class Welder {
 public:
  explicit Welder(PolygonMesh* mesh, std::size_t triangles) : mesh_(mesh) {
    index_.reserve(triangles);  // a closed surface has about triangles / 2 vertices
    mesh_->positions.reserve(triangles / 2 + 3);
  }

  void add_triangle(const float p[3][3]) {
    int v[3];
    for (int k = 0; k < 3; ++k) v[k] = vertex(p[k]);
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) return;
    mesh_->add_face({v[0], v[1], v[2]});
  }

 private:
  struct Key {
    std::uint32_t bits[3];
    bool operator==(const Key& o) const {
      return bits[0] == o.bits[0] && bits[1] == o.bits[1] && bits[2] == o.bits[2];
    }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t h = 1469598103934665603ull;
      for (std::uint32_t b : k.bits) h = (h ^ b) * 1099511628211ull;
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };

  int vertex(const float p[3]) {
    Key key;
    for (int c = 0; c < 3; ++c) {
      const float f = p[c] == 0.0f ? 0.0f : p[c];  // -0 welds with +0
      std::memcpy(&key.bits[c], &f, 4);
    }
    auto [it, inserted] = index_.emplace(key, static_cast<int>(mesh_->positions.size()));
    if (inserted) mesh_->positions.push_back({double(p[0]), double(p[1]), double(p[2])});
    return it->second;
  }

  PolygonMesh* mesh_;
  std::unordered_map<Key, int, KeyHash> index_;
};

Status check_finite(const float p[3][3], const std::string& where) {
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(p[k][c])) return MeshError(where + "a vertex coordinate is not finite");
  return Status::Ok();
}

StatusOr<MeshFile> finish(MeshFile file, std::size_t triangles) {
  if (triangles == 0) return MeshError("the STL file holds no triangle");
  if (file.mesh.num_faces() == 0) {
    return MeshError("every one of the " + std::to_string(triangles) +
                     " STL triangles has zero area (corners at fewer than three positions)");
  }
  return file;
}

StatusOr<MeshFile> ReadBinaryStl(std::string_view data, std::uint32_t count) {
  MeshFile file;
  file.format = MeshFormat::kStl;
  Welder weld(&file.mesh, count);
  const char* rec = data.data() + kStlBinaryHeaderBytes;
  for (std::uint32_t t = 0; t < count; ++t, rec += kStlBinaryTriangleBytes) {
    float p[3][3];
    std::memcpy(p, rec + 12, sizeof p);  // after the facet normal; little-endian floats
    if (Status s = check_finite(p, "triangle " + std::to_string(t) + ": "); !s.ok()) return s;
    weld.add_triangle(p);
  }
  return finish(std::move(file), count);
}

bool ParseFloat(std::string_view token, float* out) {
  double d = 0;
  if (!ParseDouble(token, &d)) return false;
  *out = static_cast<float>(d);
  return true;
}

// solid NAME / facet normal nx ny nz / outer loop / vertex x y z (3) / endloop / endfacet /
// endsolid [NAME]; several solids in one file are read one after the other.
StatusOr<MeshFile> ReadAsciiStl(std::string_view data) {
  MeshFile file;
  file.format = MeshFormat::kStl;
  Welder weld(&file.mesh, data.size() / 256);
  TextCursor cur(data, data.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0, 1, /*hash_comments=*/false);
  auto expect = [&](std::string_view want) -> Status {
    const long line = cur.line();
    const std::string_view got = cur.Token();
    if (got == want) return Status::Ok();
    return MeshError(At(line) + "expected '" + std::string(want) + "', found " +
                     (got.empty() ? std::string("the end of the file") : Quote(got)));
  };
  std::size_t triangles = 0;
  bool in_solid = false;
  while (true) {
    const long line = cur.line();
    const std::string_view token = cur.Token();
    if (token.empty()) break;
    if (token == "solid") {
      if (in_solid) return MeshError(At(line) + "'solid' inside a solid (missing 'endsolid')");
      in_solid = true;
      cur.SkipLine();  // the name, any text
      continue;
    }
    if (token == "endsolid") {
      if (!in_solid) return MeshError(At(line) + "'endsolid' without 'solid'");
      in_solid = false;
      cur.SkipLine();
      continue;
    }
    if (token != "facet") {
      return MeshError(At(line) + "expected 'facet' or 'endsolid', found " + Quote(token));
    }
    if (!in_solid) return MeshError(At(line) + "'facet' outside a solid");
    if (Status s = expect("normal"); !s.ok()) return s;
    for (int c = 0; c < 3; ++c) {
      float ignored = 0;
      const std::string_view n = cur.Token();
      if (!ParseFloat(n, &ignored)) return MeshError(At(cur.line()) + "bad normal " + Quote(n));
    }
    if (Status s = expect("outer"); !s.ok()) return s;
    if (Status s = expect("loop"); !s.ok()) return s;
    float p[3][3];
    for (int k = 0; k < 3; ++k) {
      if (Status s = expect("vertex"); !s.ok()) return s;
      for (int c = 0; c < 3; ++c) {
        const std::string_view v = cur.Token();
        if (!ParseFloat(v, &p[k][c])) {
          return MeshError(At(cur.line()) + "bad vertex coordinate " + Quote(v));
        }
      }
    }
    if (cur.Token() != "endloop") {
      return MeshError(At(cur.line()) +
                       "expected 'endloop' after three vertices (STL facets are triangles)");
    }
    if (Status s = expect("endfacet"); !s.ok()) return s;
    if (Status s = check_finite(p, At(line)); !s.ok()) return s;
    weld.add_triangle(p);
    ++triangles;
  }
  if (in_solid) return MeshError("the STL file ends inside a solid (no 'endsolid')");
  return finish(std::move(file), triangles);
}

}  // namespace

std::optional<std::uint32_t> BinaryStlCount(std::string_view bytes) {
  if (bytes.size() < kStlBinaryHeaderBytes) return std::nullopt;
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  if (bytes.size() != kStlBinaryHeaderBytes + std::uint64_t{count} * kStlBinaryTriangleBytes) {
    return std::nullopt;
  }
  return count;
}

bool LooksLikeAsciiStl(std::string_view bytes) {
  if (bytes.substr(0, 3) == "\xEF\xBB\xBF") bytes.remove_prefix(3);
  std::size_t i = 0;
  while (i < bytes.size() && (IsBlank(bytes[i]) || bytes[i] == '\n')) ++i;
  bytes.remove_prefix(i);
  if (bytes.substr(0, 5) != "solid") return false;
  if (bytes.size() > 5 && !IsBlank(bytes[5]) && bytes[5] != '\n') return false;
  return std::memchr(bytes.data(), '\0', bytes.size()) == nullptr;
}

StatusOr<MeshFile> ReadStl(std::string_view data) {
  // A binary file's size is its triangle count's (its 80-byte header may well start with
  // "solid"); anything else must be ASCII.
  if (std::optional<std::uint32_t> count = BinaryStlCount(data)) return ReadBinaryStl(data, *count);
  if (LooksLikeAsciiStl(data)) return ReadAsciiStl(data);
  if (data.size() >= kStlBinaryHeaderBytes) {
    std::uint32_t count = 0;
    std::memcpy(&count, data.data() + 80, 4);
    return MeshError(
        "neither ASCII STL (no 'solid' keyword) nor binary STL (its header says " +
        std::to_string(count) + " triangles, which take " +
        std::to_string(kStlBinaryHeaderBytes + std::uint64_t{count} * kStlBinaryTriangleBytes) +
        " bytes; the file has " + std::to_string(data.size()) + ")");
  }
  return MeshError("neither ASCII STL (no 'solid' keyword) nor binary STL (shorter than its " +
                   std::to_string(kStlBinaryHeaderBytes) + "-byte header, " +
                   std::to_string(data.size()) + " bytes)");
}

}  // namespace unfold::io::internal
