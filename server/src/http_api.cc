#include "http_api.h"

#include "http_server.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "log.h"
#include "problem.h"
#include "routes/respond.h"
#include "routes/routes.h"
#include "routes/submission.h"

namespace unfold::service {
namespace {

using HandlerResponse = httplib::Server::HandlerResponse;
using Json = nlohmann::json;

const char* reason_phrase(int status) {
  switch (status) {
    case 400:
      return "Bad request";
    case 401:
      return "Unauthorized";
    case 404:
      return "Not found";
    case 405:
      return "Method not allowed";
    case 408:
      return "Request timeout";
    case 409:
      return "Conflict";
    case 411:
      return "Length required";
    case 413:
      return "Content too large";
    case 414:
      return "URI too long";
    case 415:
      return "Unsupported media type";
    case 416:
      return "Range not satisfiable";
    case 422:
      return "Unprocessable content";
    case 429:
      return "Too many requests";
    case 431:
      return "Request header fields too large";
    case 503:
      return "Service unavailable";
    default:
      return status >= 500 ? "Internal error" : "Request error";
  }
}

// Every endpoint, by resource (routes/routes.h): a new endpoint is an entry in its resource's
// list, a new resource one more line here.
std::vector<RouteSpec> all_routes() {
  using RouteList = std::vector<RouteSpec> (*)();
  std::vector<RouteSpec> all;
  for (RouteList list : {system_routes, job_routes, result_routes, event_routes, web_routes}) {
    for (RouteSpec& spec : list()) all.push_back(std::move(spec));
  }
  return all;
}

// The routes: a path pattern ({id} = one segment), its methods and their handlers.
struct Route {
  std::string path;
  std::vector<std::string> segments;
  std::vector<std::string> methods;
  std::vector<RouteHandler> handlers;  // one per method
  // The API proper (/v1/...) takes the bearer token when one is set; the probes do not.
  bool needs_token() const { return !segments.empty() && segments.front() == "v1"; }
  // The web page (/ and /ui/..., routes/web.cc): no token (the page asks for one itself).
  bool page() const { return segments.empty() || segments.front() == "ui"; }
};

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> out;
  std::string seg;
  for (char c : path + "/") {
    if (c == '/') {
      if (!seg.empty()) out.push_back(seg);
      seg.clear();
    } else {
      seg += c;
    }
  }
  return out;
}

// all_routes() by path, the methods of each in the order they are listed.
const std::vector<Route>& routes() {
  static const std::vector<Route> table = [] {
    std::vector<Route> grouped;
    for (RouteSpec& spec : all_routes()) {
      auto it = std::find_if(grouped.begin(), grouped.end(),
                             [&](const Route& r) { return r.path == spec.path; });
      if (it == grouped.end()) {
        grouped.push_back({spec.path, split_path(spec.path), {}, {}});
        it = grouped.end() - 1;
      }
      it->methods.push_back(spec.method);
      it->handlers.push_back(std::move(spec.handler));
    }
    return grouped;
  }();
  return table;
}

bool valid_id(const std::string& s) {
  return !s.empty() && s.size() <= 64 && std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_';
  });
}

struct Match {
  const Route* route = nullptr;
  std::string id;
};

Match match_route(const std::string& path) {
  const std::vector<std::string> segs = split_path(path);
  for (const Route& r : routes()) {
    if (r.segments.size() != segs.size()) continue;
    Match m;
    bool ok = true;
    for (std::size_t i = 0; i < segs.size() && ok; ++i) {
      if (r.segments[i] == "{id}") {
        ok = valid_id(segs[i]);
        m.id = segs[i];
      } else {
        ok = r.segments[i] == segs[i];
      }
    }
    if (ok) {
      m.route = &r;
      return m;
    }
  }
  return {};
}

std::string allow_header(const Route& r) {
  std::string allow;
  for (const auto& m : r.methods) allow += (allow.empty() ? "" : ", ") + m;
  if (std::find(r.methods.begin(), r.methods.end(), "GET") != r.methods.end()) allow += ", HEAD";
  return allow + ", OPTIONS";
}

// Compares without an early exit, so the time taken does not reveal a matching prefix.
bool constant_time_equal(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

thread_local std::optional<std::chrono::steady_clock::time_point> t_request_start;

}  // namespace

// A route that could not reach the service's store (Redis down): 503, retry soon.
void send_unavailable(const Request& req, Response& res, const BackendUnavailable& e) {
  res.set_header("Retry-After", "2");
  send_problem(req, res, MakeProblem(503, "store-unavailable", "Job store unavailable", e.what()));
}

struct HttpApi::Impl {
  ServerConfig config;
  JobService* jobs;
  ServiceMetrics* metrics;
  GuardedServer server;
  std::atomic<bool> draining{false};
  DecodeSlots decode_slots;
  const ApiContext api;  // what the route handlers see

  Impl(const ServerConfig& c, JobService* j, ServiceMetrics* m)
      : config(c),
        jobs(j),
        metrics(m),
        server(c.connections),
        decode_slots(c.decode_slot_count()),
        api{config, *jobs, *metrics, server, draining, decode_slots} {}

  void setup();
  HandlerResponse pre_route(const Request& req, Response& res);
  void dispatch(const Route& route, const std::string& id, const Request& req, Response& res);
  bool cors(const Request& req, Response& res) const;
  bool early_reject(const Request& req, Response& res);

  void reject(const Request& req, Response& res, const std::string& reason, const Problem& p) {
    service::reject(*metrics, req, res, reason, p);
  }
};

bool HttpApi::Impl::cors(const Request& req, Response& res) const {
  const std::string origin = req.get_header_value("Origin");
  if (origin.empty() || config.cors_origins.empty()) return false;
  const auto& allowed = config.cors_origins;
  const bool any = std::find(allowed.begin(), allowed.end(), "*") != allowed.end();
  if (!any && std::find(allowed.begin(), allowed.end(), origin) == allowed.end()) return false;
  res.set_header("Access-Control-Allow-Origin", any ? "*" : origin.c_str());
  if (!any) res.set_header("Vary", "Origin");
  res.set_header("Access-Control-Expose-Headers", "Location, Retry-After, Idempotent-Replayed, Unfold-Parameterized-Primitives");
  return true;
}

HandlerResponse HttpApi::Impl::pre_route(const Request& req, Response& res) {
  t_request_start = std::chrono::steady_clock::now();
  const bool cors_ok = cors(req, res);
  const Match m = match_route(req.path);
  if (req.method == "OPTIONS") {
    if (m.route == nullptr) {
      send_problem(req, res,
                   MakeProblem(404, "not-found", "Not found", "no resource at " + req.path));
      return HandlerResponse::Handled;
    }
    res.status = 204;
    res.set_header("Allow", allow_header(*m.route));
    if (cors_ok) {
      res.set_header("Access-Control-Allow-Methods", allow_header(*m.route));
      res.set_header("Access-Control-Allow-Headers",
                     "Authorization, Content-Type, Idempotency-Key");
      res.set_header("Access-Control-Max-Age", "600");
    }
    return HandlerResponse::Handled;
  }
  if (m.route == nullptr) {
    send_problem(req, res,
                 MakeProblem(404, "not-found", "Not found", "no resource at " + req.path));
    return HandlerResponse::Handled;
  }
  if (config.role == "worker" && (m.route->needs_token() || m.route->page())) {
    // A worker replica solves; the API is served by the api (or all) replicas.
    send_problem(req, res,
                 MakeProblem(404, "not-found", "Not found",
                             "no resource at " + req.path + " on this replica (role worker: "
                             "only /healthz, /readyz and /metrics)"));
    return HandlerResponse::Handled;
  }
  const std::string method = req.method == "HEAD" ? "GET" : req.method;
  if (std::find(m.route->methods.begin(), m.route->methods.end(), method) ==
      m.route->methods.end()) {
    res.set_header("Allow", allow_header(*m.route));
    send_problem(req, res,
                 MakeProblem(405, "method-not-allowed", "Method not allowed",
                             req.method + " is not allowed on " + req.path));
    return HandlerResponse::Handled;
  }
  // Authorised on the route that matched, never on the raw path: every spelling that reaches a
  // /v1 handler (`//v1/jobs`, `/v1//jobs`, percent-encoded slashes) needs the token.
  if (!config.token.empty() && m.route->needs_token() &&
      !constant_time_equal(req.get_header_value("Authorization"), "Bearer " + config.token)) {
    res.set_header("WWW-Authenticate", "Bearer realm=\"unfold\"");
    reject(req, res, "unauthorized",
           MakeProblem(401, "unauthorized", "Unauthorized",
                       "this server needs 'Authorization: Bearer <token>'"));
    return HandlerResponse::Handled;
  }
  // Framing that two parsers could read two ways (request smuggling) is refused outright.
  if (req.get_header_value_count("Content-Length") > 1 ||
      (req.has_header("Transfer-Encoding") && req.has_header("Content-Length"))) {
    res.set_header("Connection", "close");
    reject(req, res, "ambiguous_length",
           MakeProblem(400, "bad-request", "Bad request",
                       "the request has more than one Content-Length, or both Content-Length "
                       "and Transfer-Encoding"));
    return HandlerResponse::Handled;
  }
  if (method != "POST") {
    // A body on a request that takes none is not read: the connection ends after the answer,
    // so those bytes are never parsed as a next request.
    const std::string length = req.get_header_value("Content-Length");
    if (req.has_header("Transfer-Encoding") || (!length.empty() && length != "0")) {
      res.set_header("Connection", "close");
    }
    dispatch(*m.route, m.id, req, res);
    return HandlerResponse::Handled;
  }
  if (early_reject(req, res)) return HandlerResponse::Handled;
  return HandlerResponse::Unhandled;  // httplib reads the bounded body, then the Post route runs
}

// Uploads: everything that can be refused without the body is refused here, before httplib
// reads it. Chunked and length-less bodies are never read (cpp-httplib 0.11.4 does not bound
// them). True when `res` now holds the refusal. (Not done from an Expect: 100-continue handler:
// httplib 0.11.4 writes such an answer without Content-Length.) httplib keeps the connection
// open after the answer whatever its Connection header says; the unread body then fails to parse
// as requests and the connection ends after at most keep_alive_max_count of them.
bool HttpApi::Impl::early_reject(const Request& req, Response& res) {
  if (req.has_header("Transfer-Encoding")) {
    res.set_header("Connection", "close");
    reject(req, res, "chunked",
           MakeProblem(411, "length-required", "Length required",
                       "chunked or other transfer-encoded uploads are not "
                       "accepted: send the body with a Content-Length"));
    return true;
  }
  if (!req.has_header("Content-Length")) {
    res.set_header("Connection", "close");
    reject(req, res, "no_length",
           MakeProblem(411, "length-required", "Length required",
                       "uploads need a Content-Length header"));
    return true;
  }
  const std::string length_text = req.get_header_value("Content-Length");
  const bool digits = !length_text.empty() && length_text.size() <= 19 &&
                      std::all_of(length_text.begin(), length_text.end(),
                                  [](unsigned char c) { return std::isdigit(c); });
  if (!digits) {
    res.set_header("Connection", "close");
    reject(req, res, "bad_length",
           MakeProblem(400, "bad-request", "Bad request", "Content-Length is not a number"));
    return true;
  }
  const unsigned long long length = std::stoull(length_text);
  if (length > config.max_upload_bytes()) {
    res.set_header("Connection", "close");
    Problem p =
        MakeProblem(413, "upload-too-large", "Content too large",
                    "the upload is " + length_text + " bytes; this server accepts at most " +
                        std::to_string(config.max_upload_bytes()) + " bytes");
    p.extensions["limit_bytes"] = config.max_upload_bytes();
    reject(req, res, "too_large", p);
    return true;
  }
  if (draining || !jobs->accepting()) {
    res.set_header("Connection", "close");
    res.set_header("Retry-After", "5");
    reject(req, res, "shutting_down",
           MakeProblem(503, "shutting-down", "Service shutting down",
                       "the server is shutting down and takes no new jobs"));
    return true;
  }
  if (std::optional<Problem> p = jobs->unready()) {
    res.set_header("Connection", "close");
    res.set_header("Retry-After", "2");
    reject(req, res, "unavailable", *p);
    return true;
  }
  return false;
}

void HttpApi::Impl::dispatch(const Route& route, const std::string& id, const Request& req,
                             Response& res) {
  const std::string method = req.method == "HEAD" ? "GET" : req.method;
  for (std::size_t i = 0; i < route.methods.size(); ++i) {
    if (route.methods[i] == method) {
      route.handlers[i](api, req, res, id);
      return;
    }
  }
  send_problem(req, res, MakeProblem(404, "not-found", "Not found", "no resource at " + req.path));
}

void HttpApi::Impl::setup() {
  server.set_payload_max_length(config.max_upload_bytes());
  server.set_pre_routing_handler([this](const Request& req, Response& res) {
    try {
      return pre_route(req, res);
    } catch (const BackendUnavailable& e) {
      send_unavailable(req, res, e);
      return HandlerResponse::Handled;
    } catch (const std::exception& e) {
      send_problem(req, res, MakeProblem(500, "internal", "Internal error", e.what()));
      return HandlerResponse::Handled;
    }
  });
  // Uploads: httplib reads the body (pre_route has checked its framing and length) and routes
  // on the exact path; every other method was answered in pre_route.
  for (const Route& route : routes()) {
    for (std::size_t i = 0; i < route.methods.size(); ++i) {
      if (route.methods[i] != "POST") continue;
      RouteHandler handler = route.handlers[i];
      server.Post(route.path, [this, handler](const Request& req, Response& res) {
        handler(api, req, res, "");
      });
    }
  }
  // Responses httplib makes itself (malformed requests, broken multipart, payload limit) and any
  // error left without a body become problem documents.
  httplib::Server::HandlerWithResponse on_error = [](const Request& req, Response& res) {
    if (!res.body.empty()) return HandlerResponse::Unhandled;
    std::string slug = res.status == 413   ? "upload-too-large"
                       : res.status == 400 ? "bad-request"
                                           : "http-error";
    send_problem(req, res,
                 MakeProblem(res.status, slug, reason_phrase(res.status),
                             res.status == 400 ? "the request is not well-formed "
                                                 "(e.g. a broken multipart body)"
                                               : ""));
    return HandlerResponse::Handled;
  };
  server.set_error_handler(on_error);
  server.set_exception_handler([](const Request& req, Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const BackendUnavailable& e) {
      send_unavailable(req, res, e);
      return;
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    send_problem(req, res, MakeProblem(500, "internal", "Internal error", what));
  });
  server.set_access_logger([this](const Request& req, const Response& res) {
    metrics->count_request(res.status);
    Json fields = {{"method", req.method},
                   {"path", req.path},
                   {"status", res.status},
                   {"bytes_out", res.body.size()},
                   {"remote", req.remote_addr}};
    const std::string length = req.get_header_value("Content-Length");
    const bool numeric =
        !length.empty() && length.size() <= 19 &&
        std::all_of(length.begin(), length.end(), [](unsigned char c) { return std::isdigit(c); });
    fields["bytes_in"] =
        req.body.empty() && numeric ? Json(std::stoull(length)) : Json(req.body.size());
    if (t_request_start) {
      fields["duration_ms"] = std::chrono::duration<double, std::milli>(
                                  std::chrono::steady_clock::now() - *t_request_start)
                                  .count();
      t_request_start.reset();
    }
    if (res.has_header("Location")) fields["job"] = res.get_header_value("Location");
    log_line("info", "request", fields);
  });
}

HttpApi::HttpApi(const ServerConfig& config, JobService* jobs, ServiceMetrics* metrics)
    : impl_(std::make_unique<Impl>(config, jobs, metrics)) {
  impl_->setup();
}

HttpApi::~HttpApi() = default;

bool HttpApi::bind(int* port) {
  const ServerConfig& c = impl_->config;
  if (c.port == 0) {
    const int p = impl_->server.bind_to_any_port(c.bind);
    if (p <= 0) return false;
    *port = p;
    return true;
  }
  if (!impl_->server.bind_to_port(c.bind, c.port)) return false;
  *port = c.port;
  return true;
}

bool HttpApi::serve() { return impl_->server.serve(); }

void HttpApi::drain() { impl_->draining = true; }

std::string HttpApi::serve_bytes(const std::string& request) {
  return impl_->server.serve_bytes(request);
}

void HttpApi::stop() {
  impl_->draining = true;
  impl_->server.shutdown();
}

}  // namespace unfold::service
