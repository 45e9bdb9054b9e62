#include "http_api.h"

#include "http_server.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "log.h"
#include "mesh_codec.h"
#include "alloc_counter.h"
#include "problem.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/bounded_json.h"
#include "unfold/json/options_json.h"

namespace unfold::service {
namespace {

using httplib::Request;
using httplib::Response;
using HandlerResponse = httplib::Server::HandlerResponse;
using Json = nlohmann::json;

constexpr const char* kProblemJson = "application/problem+json";
constexpr const char* kJson = "application/json";

std::string dump(const Json& doc) {
  return doc.dump(-1, ' ', false, Json::error_handler_t::replace);
}

void send_json(Response& res, int status, const Json& doc) {
  res.status = status;
  res.set_content(dump(doc), kJson);
}

void send_problem(const Request& req, Response& res, const Problem& p) {
  res.status = p.status;
  res.set_content(dump(p.ToJson(req.path)), kProblemJson);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// "multipart/form-data; boundary=x" -> "multipart/form-data".
std::string media_type(const std::string& header) {
  std::string t = header.substr(0, header.find(';'));
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.erase(0, 1);
  return lower(t);
}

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

// The routes: a path pattern ({id} = one segment) and its methods.
struct Route {
  std::vector<std::string> segments;
  std::vector<std::string> methods;
  // The API proper (/v1/...) takes the bearer token when one is set; the probes do not.
  bool needs_token() const { return !segments.empty() && segments.front() == "v1"; }
};

const std::vector<Route>& routes() {
  static const std::vector<Route> table = {
      {{"healthz"}, {"GET"}},
      {{"readyz"}, {"GET"}},
      {{"metrics"}, {"GET"}},
      {{"v1", "openapi.json"}, {"GET"}},
      {{"v1", "capabilities"}, {"GET"}},
      {{"v1", "jobs"}, {"GET", "POST"}},
      {{"v1", "jobs", "{id}"}, {"GET", "DELETE"}},
      {{"v1", "jobs", "{id}", "result"}, {"GET"}},
      {{"v1", "jobs", "{id}", "stats"}, {"GET"}},
      {{"v1", "jobs", "{id}", "events"}, {"GET"}},
      {{"v1", "parameterize"}, {"POST"}},
  };
  return table;
}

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

std::string route_key(const Route& r) {
  std::string key;
  for (const auto& s : r.segments) key += "/" + s;
  return key;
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

// Decoding an upload (Draco, voxel surfels, OBJ parsing) runs on the request thread before the
// job is accepted, so that every defect of the file is a 4xx; at most `n` run at once, so memory
// and cores spent on decoding stay bounded however many clients upload.
class DecodeSlots {
 public:
  explicit DecodeSlots(int n) : free_(n) {}
  void acquire() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return free_ > 0; });
    --free_;
  }
  void release() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++free_;
    }
    cv_.notify_one();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  int free_;
};

}  // namespace

struct HttpApi::Impl {
  ServerConfig config;
  JobService* jobs;
  ServiceMetrics* metrics;
  GuardedServer server;
  std::atomic<bool> draining{false};
  DecodeSlots decode_slots;

  Impl(const ServerConfig& c, JobService* j, ServiceMetrics* m)
      : config(c),
        jobs(j),
        metrics(m),
        server(c.connections),
        decode_slots(c.decode_slot_count()) {}

  void setup();
  HandlerResponse pre_route(const Request& req, Response& res);
  void dispatch(const std::string& key, const std::string& id, const Request& req, Response& res);
  bool cors(const Request& req, Response& res) const;
  bool early_reject(const Request& req, Response& res);

  // Handlers.
  void capabilities(const Request& req, Response& res);
  void submit(const Request& req, Response& res, bool synchronous);
  void get_job(const Request& req, Response& res, const std::string& id);
  void list_jobs(const Request& req, Response& res);
  void delete_job(const Request& req, Response& res, const std::string& id);
  void job_result(const Request& req, Response& res, const std::string& id);
  void job_stats(const Request& req, Response& res, const std::string& id);
  void job_events(const Request& req, Response& res, const std::string& id);
  void send_result(const Request& req, Response& res, const Job& job, const JobState& s);

  std::optional<Problem> parse_submission(const Request& req, JobInput* input,
                                          std::string* requested_format, MeshUpload* upload);
  // A 413 naming the estimate when a job would take more than the memory budget.
  std::optional<Problem> over_budget(std::size_t estimate) const {
    const std::size_t budget = config.max_job_memory_bytes();
    if (estimate <= budget) return std::nullopt;
    Problem p = MakeProblem(413, "over-memory-budget", "Job over the memory budget",
                            "the job is estimated to need " + std::to_string(estimate >> 20) +
                                " MiB; this server gives a job at most " +
                                std::to_string(budget >> 20) + " MiB (--max-job-memory-mb)");
    p.extensions["estimate_bytes"] = estimate;
    p.extensions["limit_bytes"] = budget;
    return p;
  }
  void reject(const Request& req, Response& res, const std::string& reason, const Problem& p) {
    metrics->count_rejected(reason);
    send_problem(req, res, p);
  }
  std::shared_ptr<Job> find_or_404(const Request& req, Response& res, const std::string& id) {
    auto job = jobs->find(id);
    if (!job) {
      send_problem(req, res,
                   MakeProblem(404, "job-not-found", "Job not found",
                               "no job '" + id + "' (it may have expired)"));
    }
    return job;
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
    dispatch(route_key(*m.route), m.id, req, res);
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
  return false;
}

void HttpApi::Impl::dispatch(const std::string& key, const std::string& id, const Request& req,
                             Response& res) {
  if (key == "/healthz") {
    send_json(res, 200, {{"status", "ok"}});
  } else if (key == "/readyz") {
    if (draining || !jobs->accepting()) {
      send_problem(
          req, res,
          MakeProblem(503, "shutting-down", "Service shutting down", "not accepting new jobs"));
    } else {
      send_json(res, 200, {{"status", "ready"}, {"queue_length", jobs->queue_length()}});
    }
  } else if (key == "/metrics") {
    res.status = 200;
    const ConnectionStats c = server.stats();
    res.set_content(metrics->Render(jobs->count_by_status(), jobs->queue_length(),
                                    jobs->busy_workers(), jobs->workers()) +
                        render_connection_metrics(c, server.limits().threads),
                    "text/plain; version=0.0.4; charset=utf-8");
  } else if (key == "/v1/openapi.json") {
    res.status = 200;
    res.set_content(std::string(openapi_json()), kJson);
  } else if (key == "/v1/capabilities") {
    capabilities(req, res);
  } else if (key == "/v1/jobs") {
    list_jobs(req, res);
  } else if (key == "/v1/jobs/{id}") {
    if (req.method == "DELETE") {
      delete_job(req, res, id);
    } else {
      get_job(req, res, id);
    }
  } else if (key == "/v1/jobs/{id}/result") {
    job_result(req, res, id);
  } else if (key == "/v1/jobs/{id}/stats") {
    job_stats(req, res, id);
  } else if (key == "/v1/jobs/{id}/events") {
    job_events(req, res, id);
  } else {
    send_problem(req, res,
                 MakeProblem(404, "not-found", "Not found", "no resource at " + req.path));
  }
}

void HttpApi::Impl::capabilities(const Request&, Response& res) {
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
         {"workers", jobs->workers()},
         {"max_job_memory_bytes", config.max_job_memory_bytes()},
         {"connections", config.connections.ToJson()}}},
       {"auth", config.token.empty() ? "none" : "bearer"}});
}

std::optional<Problem> HttpApi::Impl::parse_submission(const Request& req, JobInput* input,
                                                       std::string* requested_format,
                                                       MeshUpload* upload_out) {
  MeshUpload& upload = *upload_out;
  std::string options_text;
  bool has_options = false;
  const std::string type = media_type(req.get_header_value("Content-Type"));
  if (req.is_multipart_form_data()) {
    auto mesh = req.files.find("mesh");
    if (mesh == req.files.end()) {
      return MakeProblem(400, "missing-mesh", "Missing mesh",
                         "the multipart request has no part named 'mesh'");
    }
    upload.bytes = mesh->second.content;
    upload.filename = mesh->second.filename;
    upload.content_type = media_type(mesh->second.content_type);
    for (const auto& [name, part] : req.files) {
      if (name == "mesh") continue;
      if (name == "options") {
        options_text = part.content;
        has_options = true;
      } else {
        upload.resources[part.filename.empty() ? name : part.filename] = part.content;
      }
    }
    if (req.has_param("options") && !has_options) {
      options_text = req.get_param_value("options");
      has_options = true;
    }
  } else {
    if (type == "multipart/form-data") {
      return MakeProblem(400, "bad-multipart", "Malformed multipart body",
                         "multipart/form-data needs a boundary parameter");
    }
    if (type == "application/json" || type == "application/x-www-form-urlencoded") {
      return MakeProblem(415, "unsupported-media-type", "Unsupported media type",
                         "send the mesh as multipart/form-data (parts 'mesh', 'options') or as a "
                         "raw body with the mesh's media type; got " +
                             type);
    }
    if (req.body.empty()) {
      return MakeProblem(400, "missing-mesh", "Missing mesh", "the request body is empty");
    }
    upload.bytes = req.body;
    upload.content_type = type;
    if (req.has_param("filename")) upload.filename = req.get_param_value("filename");
    if (req.has_param("options")) {
      options_text = req.get_param_value("options");
      has_options = true;
    }
  }
  if (req.has_param("format")) *requested_format = req.get_param_value("format");

  // Options first: cheap, and a typo should not cost a decode.
  SolveOptions solve;
  if (has_options && !options_text.empty()) {
    if (const Status s = check_json_depth(options_text, kMaxOptionsDepth, "options"); !s.ok()) {
      Problem p = OptionsProblem(s);
      p.extensions["limit_depth"] = kMaxOptionsDepth;
      return p;
    }
    Json doc = Json::parse(options_text, nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) {
      ParameterizeOptions unused;
      const Status s = parse_options(options_text, &unused);
      Problem p = MakeProblem(400, "options-not-json", "Options are not valid JSON",
                              s.ok() ? std::string("options: invalid JSON") : s.message());
      p.extensions["key"] = "options";
      return p;
    }
    if (const Status s = parse_solve_options(doc, &solve); !s.ok()) return OptionsProblem(s);
  } else if (const Status s = parse_solve_options(Json::object(), &solve); !s.ok()) {
    return OptionsProblem(s);
  }
  const ParameterizeOptions& options = solve.parameterize;
  if (const std::size_t texture = estimate_texture_memory(solve);
      texture > config.max_job_memory_bytes()) {
    Problem p = OptionsProblem(InvalidArgument(
        "packing.resolution: a " + std::to_string(solve.atlas.packing.resolution) + "^2 atlas "
        "needs about " + std::to_string(texture >> 20) + " MiB on its own; this server gives a "
        "job at most " + std::to_string(config.max_job_memory_bytes() >> 20) + " MiB"));
    p.extensions["estimate_bytes"] = texture;
    p.extensions["limit_bytes"] = config.max_job_memory_bytes();
    return p;
  }

  // The cheap pass first: what the file's headers and counts say it will cost.
  StatusOr<MeshCost> cost = probe_request_mesh(upload);
  if (!cost.ok()) return StatusProblem(cost.status());
  if (cost->faces > static_cast<std::size_t>(config.max_faces)) {
    Problem p = MakeProblem(413, "too-many-faces", "Mesh too large",
                            "the mesh has " + std::to_string(cost->faces) +
                                " faces; this server accepts at most " +
                                std::to_string(config.max_faces));
    p.extensions["limit_faces"] = config.max_faces;
    return p;
  }
  if (std::optional<Problem> p = over_budget(estimate_job_memory(*cost, solve))) return p;

  decode_slots.acquire();
  const MemoryScope decode_memory;
  StatusOr<DecodedMesh> decoded = decode_request_mesh(upload);
  input->decode_peak_bytes = decode_memory.peak();
  decode_slots.release();
  if (!decoded.ok()) return StatusProblem(decoded.status());
  const std::size_t faces = decoded->faces;
  if (faces > static_cast<std::size_t>(config.max_faces)) {
    Problem p = MakeProblem(413, "too-many-faces", "Mesh too large",
                            "the mesh has " + std::to_string(faces) +
                                " faces; this server accepts "
                                "at most " +
                                std::to_string(config.max_faces));
    p.extensions["limit_faces"] = config.max_faces;
    return p;
  }
  // glTF pins index the vertices of each welded glTF mesh: not checked here.
  for (std::size_t i = 0; i < options.pins.size() && !decoded->is_gltf(); ++i) {
    if (static_cast<std::size_t>(options.pins[i].vertex) >= decoded->vertices) {
      Problem p = OptionsProblem(InvalidArgument(
          "options.pins[" + std::to_string(i) + "].vertex: vertex " +
          std::to_string(options.pins[i].vertex) + " does not exist (the mesh has " +
          std::to_string(decoded->vertices) + " vertices)"));
      return p;
    }
  }
  if (std::optional<Problem> p = over_budget(estimate_job_memory(MeshCost::Of(*decoded, upload), solve))) {
    return p;
  }
  if (solve.open_floor && !decoded->is_voxel()) {
    return OptionsProblem(InvalidArgument(
        "options.open_floor: applies to voxel input (vox, vol) only, not " + decoded->format));
  }
  if (StatusOr<std::string> f = result_format(*decoded, *requested_format); !f.ok()) {
    Problem p = MakeProblem(400, "invalid-parameter", "Invalid parameter", f.status().message());
    p.extensions["key"] = "format";
    return p;
  }

  std::size_t files_hash = 0;
  for (const auto& [name, data] : upload.resources) {
    files_hash = files_hash * 1000003u ^ std::hash<std::string>()(name) ^
                 (std::hash<std::string>()(data) * 7u);
  }
  input->payload_hash = std::hash<std::string>()(upload.bytes) ^ (files_hash * 131u) ^
                        (std::hash<std::string>()(dump(options_to_json(options)) +
                                                  dump(atlas_options_to_json(solve.atlas)) +
                                                  (solve.open_floor ? "f" : "") +
                                                  (solve.atlas_resolution_given ? "r" : "")) *
                         31u);
  input->upload_bytes = upload.bytes.size();
  input->memory_estimate_bytes = estimate_job_memory(MeshCost::Of(*decoded, upload), solve);
  input->mesh = std::move(decoded).value();
  input->options = std::move(solve);
  input->options_text = has_options ? options_text : "";
  input->idempotency_key = req.get_header_value("Idempotency-Key");
  return std::nullopt;
}

void HttpApi::Impl::submit(const Request& req, Response& res, bool synchronous) {
  JobInput input;
  std::string requested_format;
  MeshUpload upload;
  if (auto problem = parse_submission(req, &input, &requested_format, &upload)) {
    reject(req, res, "invalid_" + std::to_string(problem->status), *problem);
    return;
  }
  input.synchronous = synchronous;
  if (synchronous) input.idempotency_key.clear();
  std::shared_ptr<Job> job;
  switch (jobs->submit(std::move(input), &job, &upload)) {
    case JobService::Submit::kStorageFailed:
      res.set_header("Retry-After", "5");
      reject(req, res, "storage_failed",
             MakeProblem(503, "storage-failed", "Job storage unavailable",
                         "the job could not be written to the server's --data-dir"));
      return;
    case JobService::Submit::kQueueFull: {
      res.set_header("Retry-After", "2");
      reject(req, res, "queue_full",
             MakeProblem(429, "queue-full", "Too many jobs", "the job queue is full; retry later"));
      return;
    }
    case JobService::Submit::kShuttingDown:
      res.set_header("Retry-After", "5");
      reject(req, res, "shutting_down",
             MakeProblem(503, "shutting-down", "Service shutting down",
                         "the server takes no new jobs"));
      return;
    case JobService::Submit::kIdempotencyConflict: {
      Problem p = MakeProblem(422, "idempotency-key-reused", "Idempotency key reused",
                              "this Idempotency-Key was used for a different payload");
      p.extensions["key"] = "Idempotency-Key";
      reject(req, res, "idempotency_conflict", p);
      return;
    }
    case JobService::Submit::kExisting:
      res.set_header("Idempotent-Replayed", "true");
      break;
    case JobService::Submit::kAccepted:
      break;
  }
  const std::string location = "/v1/jobs/" + job->id();
  if (!synchronous) {
    res.set_header("Location", location);
    send_json(res, 202, jobs->job_json(*job));
    return;
  }
  // Synchronous: the job runs on the pool like any other; this connection thread waits.
  JobState s = job->state();
  while (!IsFinal(s.status)) {
    s = job->wait_change(s.version, std::chrono::milliseconds(200));
    if (!IsFinal(s.status) && GuardedServer::client_gone()) {
      // Nobody is left to answer: the job stops and no thread keeps waiting for it.
      jobs->cancel(job, CancelReason::kClientGone);
      send_problem(req, res,
                   MakeProblem(499, "client-closed", "Client closed the request",
                               "the client disconnected before the result was ready"));
      return;
    }
  }
  res.set_header("Content-Location", location);
  res.set_header("Link", "<" + location + "/stats>; rel=\"stats\"");
  if (s.status != JobStatus::kSucceeded) {
    Problem p = s.error ? *s.error : MakeProblem(500, "internal", "Internal error", "job failed");
    p.extensions["job"] = job->id();
    send_problem(req, res, p);
    return;
  }
  send_result(req, res, *job, s);
}

void HttpApi::Impl::send_result(const Request& req, Response& res, const Job& job,
                                const JobState& s) {
  const std::string requested = req.has_param("format") ? req.get_param_value("format") : "";
  StatusOr<std::string> format = result_format(job.input().mesh, requested);
  if (!format.ok()) {
    Problem p =
        MakeProblem(400, "invalid-parameter", "Invalid parameter", format.status().message());
    p.extensions["key"] = "format";
    send_problem(req, res, p);
    return;
  }
  std::shared_ptr<const EncodedAsset> asset = s.result;
  if (!asset || asset->format != *format) {
    StatusOr<EncodedAsset> encoded = encode_result(job.input().mesh, *s.solved, *format);
    if (!encoded.ok()) {
      // A conversion this result cannot make is the request's problem (422); anything else ours.
      Problem p = StatusProblem(encoded.status());
      if (encoded.status().code() != StatusCode::kInvalidArgument) p.status = 500;
      send_problem(req, res, p);
      return;
    }
    asset = std::make_shared<const EncodedAsset>(std::move(encoded).value());
  }
  res.status = 200;
  if (s.solved && s.solved->asset) {
    // glTF: how much of the asset got new UVs (the rest passed through, reasons in the stats).
    res.set_header("Unfold-Parameterized-Primitives",
                   std::to_string(s.solved->parameterized_primitives));
  }
  res.set_header("Content-Disposition",
                 "attachment; filename=\"" + job.id() + "." + asset->format + "\"");
  res.set_content(asset->bytes, asset->content_type.c_str());
}

void HttpApi::Impl::get_job(const Request& req, Response& res, const std::string& id) {
  if (auto job = find_or_404(req, res, id)) send_json(res, 200, jobs->job_json(*job));
}

void HttpApi::Impl::list_jobs(const Request& req, Response& res) {
  std::optional<JobStatus> status;
  if (req.has_param("status")) {
    status = JobStatusFromName(req.get_param_value("status"));
    if (!status) {
      Problem p = MakeProblem(400, "invalid-parameter", "Invalid parameter",
                              "status must be one of queued, running, succeeded, failed, canceled");
      p.extensions["key"] = "status";
      send_problem(req, res, p);
      return;
    }
  }
  std::size_t limit = 100;
  if (req.has_param("limit")) {
    const std::string text = req.get_param_value("limit");
    const bool digits =
        !text.empty() && text.size() <= 4 &&
        std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
    limit = digits ? std::stoul(text) : 0;
    if (limit < 1 || limit > 1000) {
      Problem p = MakeProblem(400, "invalid-parameter", "Invalid parameter",
                              "limit must be an integer in [1, 1000]");
      p.extensions["key"] = "limit";
      send_problem(req, res, p);
      return;
    }
  }
  const std::string after = req.has_param("after") ? req.get_param_value("after") : "";
  bool more = false;
  Json items = Json::array();
  for (const auto& listed : jobs->list(status, after, limit, &more))
    items.push_back(jobs->job_json(*listed.job, listed.state));
  Json doc = {{"jobs", items}};
  doc["next_after"] = more && !items.empty() ? Json(items.back()["id"]) : Json(nullptr);
  send_json(res, 200, doc);
}

void HttpApi::Impl::delete_job(const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(req, res, id);
  if (!job) return;
  if (jobs->cancel_or_delete(job)) {
    send_json(res, 202, jobs->job_json(*job));
  } else {
    res.status = 204;
  }
}

void HttpApi::Impl::job_result(const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(req, res, id);
  if (!job) return;
  const JobState s = job->state();
  if (s.status != JobStatus::kSucceeded) {
    Problem p =
        MakeProblem(409, "job-not-succeeded", "No result",
                    std::string("the job is ") + JobStatusName(s.status) +
                        (IsFinal(s.status) ? "" : "; poll /v1/jobs/" + id + " until it succeeds"));
    p.extensions["job_status"] = JobStatusName(s.status);
    if (s.error) p.extensions["job_error"] = s.error->ToJson();
    send_problem(req, res, p);
    return;
  }
  send_result(req, res, *job, s);
}

void HttpApi::Impl::job_stats(const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(req, res, id);
  if (!job) return;
  const JobState s = job->state();
  if (s.status != JobStatus::kSucceeded) {
    Problem p = MakeProblem(409, "job-not-succeeded", "No stats",
                            std::string("the job is ") + JobStatusName(s.status));
    p.extensions["job_status"] = JobStatusName(s.status);
    send_problem(req, res, p);
    return;
  }
  send_json(res, 200, s.stats);
}

// Server-sent events: one `job` event per change (at most ~10 a second), a comment every
// 15 s as keep-alive, the stream ends after the final state.
void HttpApi::Impl::job_events(const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(req, res, id);
  if (!job) return;
  res.status = 200;
  res.set_header("Cache-Control", "no-cache");
  auto seen = std::make_shared<std::uint64_t>(~std::uint64_t{0});
  JobService* service = jobs;
  std::atomic<bool>* stop = &draining;
  res.set_chunked_content_provider(
      "text/event-stream", [job, seen, service, stop](std::size_t, httplib::DataSink& sink) {
        JobState s = *seen == ~std::uint64_t{0} ? job->state()
                                                : job->wait_change(*seen, std::chrono::seconds(15));
        if (s.version == *seen && !IsFinal(s.status)) {
          const std::string ping = ": keep-alive\n\n";
          if (!sink.write(ping.data(), ping.size())) return false;
          if (*stop) sink.done();
          return true;
        }
        *seen = s.version;
        const std::string event = "event: job\nid: " + std::to_string(s.version) +
                                  "\ndata: " + dump(service->job_json(*job, s)) + "\n\n";
        if (!sink.write(event.data(), event.size())) return false;
        if (IsFinal(s.status)) {
          sink.done();
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        return true;
      });
}

void HttpApi::Impl::setup() {
  server.set_payload_max_length(config.max_upload_bytes());
  server.set_pre_routing_handler([this](const Request& req, Response& res) {
    try {
      return pre_route(req, res);
    } catch (const std::exception& e) {
      send_problem(req, res, MakeProblem(500, "internal", "Internal error", e.what()));
      return HandlerResponse::Handled;
    }
  });
  server.Post("/v1/jobs", [this](const Request& req, Response& res) { submit(req, res, false); });
  server.Post("/v1/parameterize",
              [this](const Request& req, Response& res) { submit(req, res, true); });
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
