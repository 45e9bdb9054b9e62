// The web page (issue 19, docs/web.md): `/` (index.html), every embedded `/ui/...` file
// (web_assets.h: the page's own files, three.js, the options schema) and /ui/config.json, made
// here. No token (the page asks for one itself; /v1 keeps needing it) and not on a worker replica
// (http_api.cc: Route::page()). Every answer carries the page's Content-Security-Policy, nosniff,
// no-referrer, `Cache-Control: no-cache` with a strong ETag (If-None-Match -> 304) and
// `Vary: Accept-Encoding`; the gzip bytes embedded at build time when the client accepts gzip.
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "routes/respond.h"
#include "routes/routes.h"
#include "web_assets.h"

namespace unfold::service {
namespace {

constexpr const char* kContentSecurityPolicy =
    "default-src 'none'; script-src 'self' 'wasm-unsafe-eval'; style-src 'self'; "
    "img-src 'self' blob: data:; connect-src 'self' blob:; worker-src 'self' blob:; base-uri 'none'; "
    "form-action 'none'; frame-ancestors 'none'";

std::string trim(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t at = s.find(sep); ; at = s.find(sep, start)) {
    out.push_back(trim(s.substr(start, at == std::string::npos ? std::string::npos : at - start)));
    if (at == std::string::npos) break;
    start = at + 1;
  }
  return out;
}

// Whether Accept-Encoding (RFC 9110, 12.5.3) allows gzip: `gzip` (or `x-gzip`) with a q above
// 0, or `*` above 0 when gzip is not named.
bool accepts_gzip(const Request& req) {
  bool named = false, allowed = false, any = false;
  for (std::size_t i = 0; i < req.get_header_value_count("Accept-Encoding"); ++i) {
    for (const std::string& item : split(req.get_header_value("Accept-Encoding", i), ',')) {
      const std::vector<std::string> parts = split(item, ';');
      std::string coding = parts.front();
      std::transform(coding.begin(), coding.end(), coding.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      double q = 1.0;
      for (std::size_t p = 1; p < parts.size(); ++p) {
        if (parts[p].size() > 2 && (parts[p][0] == 'q' || parts[p][0] == 'Q') &&
            parts[p][1] == '=') {
          q = std::strtod(parts[p].c_str() + 2, nullptr);
        }
      }
      if (coding == "gzip" || coding == "x-gzip") {
        named = true;
        allowed = allowed || q > 0;
      } else if (coding == "*") {
        any = q > 0;
      }
    }
  }
  return named ? allowed : any;
}

// Whether If-None-Match names `etag` (weak comparison, as RFC 9110 13.1.2 asks) or is `*`.
bool none_match(const Request& req, std::string_view etag) {
  for (std::size_t i = 0; i < req.get_header_value_count("If-None-Match"); ++i) {
    for (std::string tag : split(req.get_header_value("If-None-Match", i), ',')) {
      if (tag == "*") return true;
      if (tag.rfind("W/", 0) == 0) tag = tag.substr(2);
      if (tag == etag) return true;
    }
  }
  return false;
}

// The headers of every page answer, then the body (or 304). `gzip` empty: never encoded.
void send_page(const Request& req, Response& res, std::string_view content_type,
               std::string_view identity, std::string_view gzip, std::string_view etag) {
  const bool use_gzip = !gzip.empty() && accepts_gzip(req);
  // httplib 0.11.4 (built with zlib and brotli) compresses every text/*, JSON and SVG body it
  // writes when the request accepts gzip or br, whatever Content-Encoding the handler set: the
  // encoding is chosen here, so the request's Accept-Encoding is dropped before httplib reads it.
  // (The Request is httplib's own non-const object, handed to handlers as const.)
  const_cast<Request&>(req).headers.erase("Accept-Encoding");
  res.set_header("Content-Security-Policy", kContentSecurityPolicy);
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("Cache-Control", "no-cache");
  res.set_header("ETag", std::string(etag));
  res.set_header("Vary", "Accept-Encoding");
  if (none_match(req, etag)) {
    res.status = 304;
    return;
  }
  res.status = 200;
  if (use_gzip) res.set_header("Content-Encoding", "gzip");
  const std::string_view body = use_gzip ? gzip : identity;
  res.set_content(body.data(), body.size(), std::string(content_type));
}

void config_json(const ApiContext& api, const Request& req, Response& res, const std::string&) {
  const std::string body = dump({{"auth", api.config.token.empty() ? "none" : "bearer"},
                                 {"version", UNFOLD_VERSION},
                                 {"api", "/v1"}});
  send_page(req, res, kJson, body, "", body_etag(body));
}

}  // namespace

std::vector<RouteSpec> web_routes() {
  std::vector<RouteSpec> routes;
  for (const WebAsset& asset : web_assets()) {
    const WebAsset* a = &asset;
    routes.push_back({"GET", std::string(a->path),
                      [a](const ApiContext&, const Request& req, Response& res,
                          const std::string&) {
                        send_page(req, res, a->content_type, a->identity, a->gzip, a->etag);
                      }});
  }
  routes.push_back({"GET", "/ui/config.json", config_json});
  return routes;
}

}  // namespace unfold::service
