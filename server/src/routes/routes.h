// The API's endpoints, by resource: each routes/*.cc file lists its own (method, path, handler)
// and http_api.cc registers every list in one place (all_routes). Adding an endpoint is one entry
// in its resource's list; a new resource is one more file and one line in all_routes.
// Includes httplib (http_server.h): never include Eigen beside it.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "config.h"
#include "http_server.h"
#include "jobs.h"
#include "service_metrics.h"

namespace unfold::service {

class DecodeSlots;

// The route files' names for httplib's request and response.
using Request = httplib::Request;
using Response = httplib::Response;

// What a handler may use: the service behind the HTTP edge.
struct ApiContext {
  const ServerConfig& config;
  JobService& jobs;
  ServiceMetrics& metrics;
  GuardedServer& server;
  const std::atomic<bool>& draining;  // SIGTERM: readiness off, streams end
  DecodeSlots& decode_slots;          // bounds the uploads decoded at once (routes/submission.h)
};

// `id`: the path's {id} segment ("" for a path without one).
using RouteHandler = std::function<void(const ApiContext& api, const Request& req,
                                        Response& res, const std::string& id)>;

// One method on one path pattern ({id} = one segment of letters, digits, '-' and '_').
// GET routes also answer HEAD. A POST route's handler runs after httplib has read the body
// (bounded by the pre-routing checks); every other one runs before, with no body read.
struct RouteSpec {
  std::string method;
  std::string path;
  RouteHandler handler;
};

// /healthz, /readyz, /metrics, /v1/openapi.json, /v1/capabilities (routes/system.cc).
std::vector<RouteSpec> system_routes();
// /v1/jobs, /v1/jobs/{id}, /v1/parameterize (routes/jobs.cc).
std::vector<RouteSpec> job_routes();
// /v1/jobs/{id}/result, /v1/jobs/{id}/stats, /v1/jobs/{id}/uv.png (routes/results.cc).
std::vector<RouteSpec> result_routes();
// /v1/jobs/{id}/events (routes/events.cc).
std::vector<RouteSpec> event_routes();
// The web page: /, every embedded /ui/... file and /ui/config.json (routes/web.cc).
std::vector<RouteSpec> web_routes();

// A succeeded job's result in the ?format= asked for (default: the job's own), converted when
// it was not kept encoded in that format: the answer of GET .../result and of POST
// /v1/parameterize (routes/results.cc).
void send_result(const ApiContext& api, const Request& req, Response& res, const Job& job,
                 const JobState& state);

}  // namespace unfold::service
