// The web page's files (issue 19, docs/web.md), embedded at build time by
// server/tools/embed_assets.cc into a generated web_assets.cc (server/CMakeLists.txt): the page's
// own files of server/web/, three.js from server/web/node_modules/three, and the options JSON
// Schema. Served by routes/web.cc. Plain C++: no httplib, no Eigen.
#pragma once

#include <string_view>
#include <vector>

namespace unfold::service {

struct WebAsset {
  std::string_view path;          // "/" or "/ui/..."
  std::string_view content_type;  // "text/javascript; charset=utf-8", ...
  std::string_view identity;      // the bytes as served without Content-Encoding
  std::string_view gzip;          // the same gzip-encoded, or empty when that is not smaller
  std::string_view etag;          // strong: "\"<128 bits of the identity bytes' SHA-256>\""
};

// Every embedded asset, each path once.
const std::vector<WebAsset>& web_assets();

}  // namespace unfold::service
