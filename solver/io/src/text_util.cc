// Number parsing / formatting, the text cursor and PLY type tables.
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <system_error>

#include "io_internal.h"

namespace unfold::io::internal {

bool ParseDouble(std::string_view token, double* out) {
  if (token.empty()) return false;
  if (token[0] == '+') {
    token.remove_prefix(1);
    if (token.empty() || token[0] == '-' || token[0] == '+') return false;
  }
  const char* first = token.data();
  const char* last = first + token.size();
  auto [ptr, ec] = std::from_chars(first, last, *out, std::chars_format::general);
  if (ptr != last) return false;
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves the value alone here; strtod gives +-HUGE_VAL or the (sub)normal/zero.
    char buf[128];
    if (token.size() >= sizeof(buf)) return false;
    std::memcpy(buf, token.data(), token.size());
    buf[token.size()] = '\0';
    *out = std::strtod(buf, nullptr);
    return true;
  }
  return ec == std::errc();
}

bool ParseInt64(std::string_view token, std::int64_t* out) {
  if (token.empty()) return false;
  if (token[0] == '+') {
    token.remove_prefix(1);
    if (token.empty() || token[0] == '-' || token[0] == '+') return false;
  }
  const char* first = token.data();
  const char* last = first + token.size();
  std::int64_t value = 0;
  auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || ptr != last) return false;
  *out = value;
  return true;
}

void AppendDouble(std::string* out, double value) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  if (ec != std::errc()) {
    out->append("0");
    return;
  }
  out->append(buf, ptr);
}

void AppendFloat(std::string* out, float value) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  if (ec != std::errc()) {
    out->append("0");
    return;
  }
  out->append(buf, ptr);
}

void AppendInt(std::string* out, std::int64_t value) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  if (ec != std::errc()) {
    out->append("0");
    return;
  }
  out->append(buf, ptr);
}

std::string Quote(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f && c != '\'') {
      out.push_back(static_cast<char>(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      out.append(buf);
    }
  }
  if (token.size() > kMax) out.append("...");
  out.push_back('\'');
  return out;
}

// ---- TextCursor
// ----------------------------------------------------------------------------------

void TextCursor::SkipBlanks(bool cross_lines) {
  const std::size_t n = data_.size();
  while (pos_ < n) {
    const char c = data_[pos_];
    if (IsBlank(c)) {
      ++pos_;
    } else if (c == '\n') {
      if (!cross_lines) return;
      ++pos_;
      ++line_;
    } else if (c == '#' && hash_comments_) {
      while (pos_ < n && data_[pos_] != '\n') ++pos_;
    } else {
      return;
    }
  }
}

std::string_view TextCursor::TakeToken() {
  const std::size_t n = data_.size();
  const std::size_t start = pos_;
  while (pos_ < n) {
    const char c = data_[pos_];
    if (IsBlank(c) || c == '\n' || (c == '#' && hash_comments_)) break;
    ++pos_;
  }
  return data_.substr(start, pos_ - start);
}

std::string_view TextCursor::Token() {
  SkipBlanks(true);
  return TakeToken();
}

std::string_view TextCursor::TokenOnLine() {
  SkipBlanks(false);
  return TakeToken();
}

void TextCursor::SkipLine() {
  const std::size_t n = data_.size();
  while (pos_ < n && data_[pos_] != '\n') ++pos_;
  if (pos_ < n) {
    ++pos_;
    ++line_;
  }
}

// ---- PLY types ---------------------------------------------------------------------------------

std::size_t PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 1;
}

const char* PlyTypeName(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
      return "char";
    case PlyType::kUint8:
      return "uchar";
    case PlyType::kInt16:
      return "short";
    case PlyType::kUint16:
      return "ushort";
    case PlyType::kInt32:
      return "int";
    case PlyType::kUint32:
      return "uint";
    case PlyType::kFloat32:
      return "float";
    case PlyType::kFloat64:
      return "double";
  }
  return "uchar";
}

bool PlyTypeIsInteger(PlyType type) {
  return type != PlyType::kFloat32 && type != PlyType::kFloat64;
}

bool ParsePlyType(std::string_view name, PlyType* type) {
  struct Entry {
    const char* name;
    PlyType type;
  };
  static constexpr Entry kTypes[] = {
      {"char", PlyType::kInt8},       {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},     {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},   {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},     {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},   {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64},
  };
  for (const Entry& e : kTypes) {
    if (name == e.name) {
      *type = e.type;
      return true;
    }
  }
  return false;
}

}  // namespace unfold::io::internal
