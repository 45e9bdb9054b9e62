// Internal pieces shared by the OBJ / OFF / PLY / STL readers and writers (not installed).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "unfold/io/mesh_io.h"

namespace unfold::io::internal {

// Per-format entry points. `bytes` is never empty when these are called.
StatusOr<MeshFile> ReadObj(std::string_view bytes);
StatusOr<MeshFile> ReadOff(std::string_view bytes);
StatusOr<MeshFile> ReadPly(std::string_view bytes);
StatusOr<MeshFile> ReadStl(std::string_view bytes);
// Binary STL: an 80-byte header, a uint32 triangle count, 50 bytes a triangle (normal, three
// corners as little-endian float32, a uint16 attribute count).
constexpr std::size_t kStlBinaryHeaderBytes = 84;
constexpr std::size_t kStlBinaryTriangleBytes = 50;
// The triangle count of a binary STL, when the size is exactly what its header's count takes
// (binary STL has no magic: this is how it is recognised).
std::optional<std::uint32_t> BinaryStlCount(std::string_view bytes);
// ASCII STL: the first keyword is "solid" and no NUL byte follows.
bool LooksLikeAsciiStl(std::string_view bytes);
// `source` and `uv` have been validated (indices in range, uv.size() == V, all finite).
// corner_uv (optional): wedge UVs, one index into uv per face corner; else uv is per vertex.
std::string EncodeObj(const MeshFile& source, const std::vector<Vec2d>& uv,
                      const std::vector<int>* corner_uv = nullptr);
std::string EncodePly(const MeshFile& source, const std::vector<Vec2d>& uv);

// ---- numbers ---------------------------------------------------------------------------------

// The whole token is a decimal floating-point number (leading '+' allowed; "nan"/"inf" accepted
// and returned as such; out-of-range magnitudes become +-inf or 0 as strtod would give).
bool ParseDouble(std::string_view token, double* out);
// The whole token is a decimal integer (leading '+' allowed) that fits in int64.
bool ParseInt64(std::string_view token, std::int64_t* out);

// Shortest text that reads back to the same value.
void AppendDouble(std::string* out, double value);
void AppendFloat(std::string* out, float value);
void AppendInt(std::string* out, std::int64_t value);

// A token quoted for an error message: at most 40 characters, non-printable bytes as \xHH.
std::string Quote(std::string_view token);

inline bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits off the next blank-separated token of `rest` (empty when none is left).
inline std::string_view NextToken(std::string_view* rest) {
  std::size_t i = 0;
  const std::size_t n = rest->size();
  while (i < n && IsBlank((*rest)[i])) ++i;
  std::size_t j = i;
  while (j < n && !IsBlank((*rest)[j])) ++j;
  std::string_view token = rest->substr(i, j - i);
  rest->remove_prefix(j);
  return token;
}

// ---- text cursor (OFF, ASCII PLY) --------------------------------------------------------------

// Walks a text buffer token by token, counting lines. With `hash_comments`, '#' starts a comment
// that runs to the end of the line.
class TextCursor {
 public:
  TextCursor(std::string_view data, std::size_t pos, long line, bool hash_comments)
      : data_(data), pos_(pos), line_(line), hash_comments_(hash_comments) {}

  // Skips blanks and comments; across line breaks too when `cross_lines`.
  void SkipBlanks(bool cross_lines);
  // Next token, crossing line breaks. Empty at the end of the data.
  std::string_view Token();
  // Next token on the current line only; empty when the line (or the data) has no more.
  std::string_view TokenOnLine();
  // Moves past the end of the current line.
  void SkipLine();
  bool AtEnd() const { return pos_ >= data_.size(); }
  long line() const { return line_; }
  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return pos_ < data_.size() ? data_.size() - pos_ : 0; }

 private:
  std::string_view TakeToken();
  std::string_view data_;
  std::size_t pos_;
  long line_;
  bool hash_comments_;
};

// ---- PLY types ---------------------------------------------------------------------------------

std::size_t PlyTypeSize(PlyType type);
const char* PlyTypeName(PlyType type);
bool ParsePlyType(std::string_view name, PlyType* type);
bool PlyTypeIsInteger(PlyType type);

// "[ST][C][N][4][n]OFF"; says whether the 4 and n prefixes were present.
bool OffKeyword(std::string_view token, bool* four_d, bool* n_dim);

// Status helpers.
inline Status MeshError(std::string message) { return InvalidMesh(std::move(message)); }

}  // namespace unfold::io::internal
