// The probes and the service's self-description: /healthz, /readyz, /metrics,
// /v1/openapi.json, /v1/capabilities.
#include <string>

#include "http_api.h"
#include "mesh_codec.h"
#include "problem.h"
#include "routes/respond.h"
#include "routes/routes.h"
#include "unfold/parameterize.h"

namespace unfold::service {
namespace {

using Json = nlohmann::json;

std::string render_connection_metrics(const ConnectionStats& c, int threads) {
  std::string o =
      "# HELP unfold_http_connections Client connections held.\n"
      "# TYPE unfold_http_connections gauge\nunfold_http_connections " +
      std::to_string(c.open) +
      "\n# HELP unfold_http_connections_waiting Connections waiting for a request's headers "
      "(no thread held).\n# TYPE unfold_http_connections_waiting gauge\n"
      "unfold_http_connections_waiting " +
      std::to_string(c.waiting) +
      "\n# HELP unfold_http_threads_busy Request threads serving a request.\n"
      "# TYPE unfold_http_threads_busy gauge\nunfold_http_threads_busy " +
      std::to_string(c.busy) +
      "\n# HELP unfold_http_threads Request threads.\n# TYPE unfold_http_threads gauge\n"
      "unfold_http_threads " +
      std::to_string(threads) +
      "\n# HELP unfold_http_connections_refused_total Connections closed by the connection "
      "limits, by reason.\n# TYPE unfold_http_connections_refused_total counter\n";
  for (const auto& [reason, n] : c.refused) {
    o += "unfold_http_connections_refused_total{reason=\"" + reason + "\"} " + std::to_string(n) +
         "\n";
  }
  return o;
}

void healthz(const ApiContext&, const Request&, Response& res, const std::string&) {
  send_json(res, 200, {{"status", "ok"}});
}

void readyz(const ApiContext& api, const Request& req, Response& res, const std::string&) {
  if (api.draining || !api.jobs.accepting()) {
    send_problem(
        req, res,
        MakeProblem(503, "shutting-down", "Service shutting down", "not accepting new jobs"));
  } else if (std::optional<Problem> p = api.jobs.unready()) {
    send_problem(req, res, *p);
  } else {
    send_json(res, 200, {{"status", "ready"}, {"queue_length", api.jobs.queue_length()}});
  }
}

void metrics(const ApiContext& api, const Request&, Response& res, const std::string&) {
  res.status = 200;
  const ConnectionStats c = api.server.stats();
  res.set_content(api.metrics.Render(api.jobs.count_by_status(), api.jobs.queue_length(),
                                     api.jobs.busy_workers(), api.jobs.workers()) +
                      render_connection_metrics(c, api.server.limits().threads) +
                      api.jobs.render_metrics(),
                  "text/plain; version=0.0.4; charset=utf-8");
}

void openapi(const ApiContext&, const Request&, Response& res, const std::string&) {
  res.status = 200;
  res.set_content(std::string(openapi_json()), kJson);
}

void capabilities(const ApiContext& api, const Request&, Response& res, const std::string&) {
  const ServerConfig& config = api.config;
  Json inputs = Json::array(), outputs = Json::array(), formats = Json::array();
  for (const auto& f : known_formats()) {
    if (f.input) inputs.push_back(f.name);
    if (f.output) outputs.push_back(f.name);
    formats.push_back({{"name", f.name},
                       {"extensions", f.extensions},
                       {"media_types", f.media_types},
                       {"input", f.input},
                       {"output", f.output}});
  }
  send_json(
      res, 200,
      {{"api_version", "v1"},
       {"version", UNFOLD_VERSION},
       {"input_formats", inputs},
       {"output_formats", outputs},
       {"formats", formats},
       {"presets", preset_names()},
       {"limits",
        {{"max_upload_bytes", config.max_upload_bytes()},
         {"max_faces", config.max_faces},
         {"job_timeout_s", config.job_timeout_s},
         {"result_ttl_s", config.result_ttl_s},
         {"max_jobs_kept", config.max_jobs_kept},
         {"max_results_bytes", static_cast<std::uint64_t>(config.max_results_mb * 1024 * 1024)},
         {"queue", config.queue},
         {"workers", api.jobs.workers()},
         {"max_job_memory_bytes", config.max_job_memory_bytes()},
         {"connections", config.connections.ToJson()}}},
       {"auth", config.token.empty() ? "none" : "bearer"}});
}

}  // namespace

std::vector<RouteSpec> system_routes() {
  return {
      {"GET", "/healthz", healthz},
      {"GET", "/readyz", readyz},
      {"GET", "/metrics", metrics},
      {"GET", "/v1/openapi.json", openapi},
      {"GET", "/v1/capabilities", capabilities},
  };
}

}  // namespace unfold::service
