// The HTTP edge (API v1): the route table, the checks before any handler (CORS, bearer auth,
// framing, upload limits), problem+json for httplib's own errors, access logs. The handlers, by
// resource, are in routes/ (routes/routes.h); they stay thin: they turn requests into JobInput
// and jobs into responses. Only the edge (http_api.cc, http_server.cc, routes/) includes
// httplib.h, which must never share a translation unit with Eigen.
#pragma once

#include <memory>
#include <string_view>

#include "config.h"
#include "jobs.h"
#include "service_metrics.h"

namespace unfold::service {

// proto/openapi.json, embedded at build time (openapi_embed.cc).
std::string_view openapi_json();

class HttpApi {
 public:
  HttpApi(const ServerConfig& config, JobService* jobs, ServiceMetrics* metrics);
  ~HttpApi();
  HttpApi(const HttpApi&) = delete;
  HttpApi& operator=(const HttpApi&) = delete;

  // Binds the listening socket; false (and a log line) when that fails. Returns the port.
  bool bind(int* port);
  // Serves until stop() (blocking; call from its own thread).
  bool serve();
  // Readiness off, new jobs answered 503; reads still served.
  void drain();
  // Stops the listener and the connection threads.
  void stop();
  // One connection's bytes through the whole request path (parsing, routing, submission) with
  // no socket: GuardedServer::serve_bytes. For the fuzzer.
  std::string serve_bytes(const std::string& request);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unfold::service
