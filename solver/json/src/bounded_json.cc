#include "unfold/json/bounded_json.h"

#include <string>

namespace unfold {
namespace {

using Json = nlohmann::json;

// Counts levels only; stops the parse (returns false) at the first level past the bound.
struct DepthBound : nlohmann::json_sax<Json> {
  explicit DepthBound(int limit) : max_depth(limit) {}
  int depth = 0;
  const int max_depth;
  bool too_deep = false;
  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return push(); }
  bool key(string_t&) override { return true; }
  bool end_object() override { return --depth, true; }
  bool start_array(std::size_t) override { return push(); }
  bool end_array() override { return --depth, true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }
  bool push() {
    too_deep = ++depth > max_depth;
    return !too_deep;
  }
};

// The byte offset of the bracket that went one level too deep (the SAX interface reports no
// positions, so this scan finds it: strings skipped, escapes honoured).
std::size_t offset_of_level(std::string_view text, int level) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth == level) return i;
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return text.size();
}

}  // namespace

Status check_json_depth(std::string_view text, int max_depth, std::string_view what) {
  DepthBound sax(max_depth);
  Json::sax_parse(text.begin(), text.end(), &sax, nlohmann::json::input_format_t::json,
                  /*strict=*/false);
  if (!sax.too_deep) return Status::Ok();
  return InvalidArgument(std::string(what) + ": nests deeper than " + std::to_string(max_depth) +
                         " levels (at byte " +
                         std::to_string(offset_of_level(text, max_depth + 1)) + ")");
}

Json parse_json_bounded(std::string_view text, int max_depth, Status* depth_error) {
  *depth_error = check_json_depth(text, max_depth, "JSON");
  if (!depth_error->ok()) return Json(Json::value_t::discarded);
  return Json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
}

}  // namespace unfold
