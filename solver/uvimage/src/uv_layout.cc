// The UV layout of an OBJ text (uv_image.h): positions, texture coordinates and the faces'
// v/vt corners, polygons fan-triangulated. A small reader of its own, since unfold_io's OBJ
// reader keeps one UV per vertex and drops the file's `vt` lines.
#include <cerrno>
#include <cstdlib>
#include <string>

#include "unfold/uvimage/uv_image.h"

namespace unfold::uvimage {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// The whitespace-separated tokens of one line.
std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

bool parse_double(std::string_view token, double* out) {
  const std::string s(token);
  char* end = nullptr;
  errno = 0;
  *out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size();
}

bool parse_int(std::string_view token, long* out) {
  const std::string s(token);
  char* end = nullptr;
  errno = 0;
  *out = std::strtol(s.c_str(), &end, 10);
  return !s.empty() && end == s.c_str() + s.size() && errno == 0;
}

// A 1-based or negative (relative) OBJ index into a list of `count` entries, 0-based; -1 when it
// names no entry.
int resolve(long index, std::size_t count) {
  const long n = static_cast<long>(count);
  const long i = index > 0 ? index - 1 : n + index;
  return index != 0 && i >= 0 && i < n ? static_cast<int>(i) : -1;
}

Status bad_line(std::size_t line, const std::string& what) {
  return InvalidMesh("obj line " + std::to_string(line) + ": " + what);
}

}  // namespace

StatusOr<UvLayout> uv_layout_from_obj(std::string_view obj) {
  UvLayout layout;
  std::size_t line_no = 0;
  std::size_t at = 0;
  std::vector<int> corner_v, corner_vt;
  while (at < obj.size()) {
    std::size_t end = obj.find('\n', at);
    if (end == std::string_view::npos) end = obj.size();
    const std::string_view line = obj.substr(at, end - at);
    at = end + 1;
    ++line_no;
    const std::vector<std::string_view> t = tokens(line);
    if (t.empty()) continue;
    if (t[0] == "v") {
      std::array<double, 3> p{};
      if (t.size() < 4) return bad_line(line_no, "a vertex needs x y z");
      for (int k = 0; k < 3; ++k) {
        if (!parse_double(t[1 + k], &p[k])) return bad_line(line_no, "bad vertex coordinate");
      }
      layout.positions.push_back(p);
    } else if (t[0] == "vt") {
      std::array<double, 2> uv{};
      if (t.size() < 2) return bad_line(line_no, "a texture coordinate needs u [v]");
      for (std::size_t k = 0; k < 2 && 1 + k < t.size(); ++k) {
        if (!parse_double(t[1 + k], &uv[k])) return bad_line(line_no, "bad texture coordinate");
      }
      layout.uvs.push_back(uv);
    } else if (t[0] == "f") {
      if (t.size() < 4) return bad_line(line_no, "a face needs at least 3 corners");
      corner_v.clear();
      corner_vt.clear();
      for (std::size_t k = 1; k < t.size(); ++k) {
        const std::string_view c = t[k];
        const std::size_t slash = c.find('/');
        if (slash == std::string_view::npos) {
          return bad_line(line_no, "face corner '" + std::string(c) + "' has no texture coordinate");
        }
        const std::size_t slash2 = c.find('/', slash + 1);
        const std::string_view vt_text =
            c.substr(slash + 1, slash2 == std::string_view::npos ? std::string_view::npos
                                                                  : slash2 - slash - 1);
        long vi = 0, ti = 0;
        if (!parse_int(c.substr(0, slash), &vi)) {
          return bad_line(line_no, "bad vertex index in '" + std::string(c) + "'");
        }
        if (vt_text.empty()) {
          return bad_line(line_no, "face corner '" + std::string(c) + "' has no texture coordinate");
        }
        if (!parse_int(vt_text, &ti)) {
          return bad_line(line_no, "bad texture coordinate index in '" + std::string(c) + "'");
        }
        const int v = resolve(vi, layout.positions.size());
        const int vt = resolve(ti, layout.uvs.size());
        if (v < 0) return bad_line(line_no, "vertex index " + std::to_string(vi) + " out of range");
        if (vt < 0) {
          return bad_line(line_no, "texture coordinate index " + std::to_string(ti) + " out of range");
        }
        corner_v.push_back(v);
        corner_vt.push_back(vt);
      }
      for (std::size_t k = 1; k + 1 < corner_v.size(); ++k) {
        layout.position_triangles.push_back({corner_v[0], corner_v[k], corner_v[k + 1]});
        layout.uv_triangles.push_back({corner_vt[0], corner_vt[k], corner_vt[k + 1]});
      }
    }
  }
  return layout;
}

}  // namespace unfold::uvimage
