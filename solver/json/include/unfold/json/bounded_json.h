// JSON from outside the process (request options, `?options=`, records read back from
// --data-dir) parsed with its nesting bounded. nlohmann's parser is iterative, but copying,
// comparing and dumping a document recurse once per level: a document of 50,000 nested
// brackets overflows the stack there. The bound is checked by a SAX pass that stops at the
// first level too deep, before any tree is built, in time linear in the text.
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>

#include "unfold/status.h"

namespace unfold {

// Options documents are 3-4 levels deep; 64 leaves room for any client's extras.
constexpr int kMaxOptionsDepth = 64;
// Stored job records hold stats documents (a few levels) and problem documents.
constexpr int kMaxRecordDepth = 128;

// kInvalidArgument "<what>: nests deeper than <max_depth> levels (at byte <offset>)" when the
// text opens more than max_depth objects or arrays at once; Ok otherwise (a syntax error is
// left to the parser that follows).
Status check_json_depth(std::string_view text, int max_depth, std::string_view what);

// check_json_depth, then nlohmann's parse without exceptions: a discarded value on a syntax
// error, *depth_error set (and a discarded value) when too deep.
nlohmann::json parse_json_bounded(std::string_view text, int max_depth, Status* depth_error);

}  // namespace unfold
