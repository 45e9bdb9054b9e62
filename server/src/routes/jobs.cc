// The jobs resource: submitting (POST /v1/jobs, and POST /v1/parameterize, which waits for the
// result), listing, reading and canceling or deleting a job.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <optional>
#include <string>

#include "routes/respond.h"
#include "routes/routes.h"
#include "routes/submission.h"

namespace unfold::service {
namespace {

using Json = nlohmann::json;

void submit(const ApiContext& api, const Request& req, Response& res, bool synchronous) {
  JobInput input;
  std::string requested_format;
  MeshUpload upload;
  // The upload's bytes are moved out of the request (parse_submission): httplib hands a handler
  // a const Request, but it is the server's own non-const object for this request, and after
  // the handler only the access log reads it (bytes_in falls back to Content-Length when the
  // body is empty).
  if (auto problem = parse_submission(api.config, api.decode_slots, const_cast<Request&>(req),
                                      &input, &requested_format, &upload)) {
    reject(api.metrics, req, res, "invalid_" + std::to_string(problem->status), *problem);
    return;
  }
  input.synchronous = synchronous;
  if (synchronous) input.idempotency_key.clear();
  std::shared_ptr<Job> job;
  const JobService::Submit submitted = api.jobs.submit(std::move(input), &job, &upload);
  // Stored (or refused): the synchronous wait below does not hold the upload's bytes.
  upload = MeshUpload{};
  switch (submitted) {
    case JobService::Submit::kStorageFailed:
      res.set_header("Retry-After", "5");
      reject(api.metrics, req, res, "storage_failed",
             MakeProblem(503, "storage-failed", "Job storage unavailable",
                         "the job could not be written to the server's --data-dir"));
      return;
    case JobService::Submit::kQueueFull: {
      res.set_header("Retry-After", "2");
      reject(api.metrics, req, res, "queue_full",
             MakeProblem(429, "queue-full", "Too many jobs", "the job queue is full; retry later"));
      return;
    }
    case JobService::Submit::kShuttingDown:
      res.set_header("Retry-After", "5");
      reject(api.metrics, req, res, "shutting_down",
             MakeProblem(503, "shutting-down", "Service shutting down",
                         "the server takes no new jobs"));
      return;
    case JobService::Submit::kIdempotencyConflict: {
      Problem p = MakeProblem(422, "idempotency-key-reused", "Idempotency key reused",
                              "this Idempotency-Key was used for a different payload");
      p.extensions["key"] = "Idempotency-Key";
      reject(api.metrics, req, res, "idempotency_conflict", p);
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
    send_json(res, 202, api.jobs.job_json(*job));
    return;
  }
  // Synchronous: the job runs on the pool like any other; this connection thread waits.
  JobState s = job->state();
  while (!IsFinal(s.status)) {
    s = api.jobs.wait_change(*job, s.version, std::chrono::milliseconds(200));
    if (!IsFinal(s.status) && GuardedServer::client_gone()) {
      // Nobody is left to answer: the job stops and no thread keeps waiting for it.
      api.jobs.cancel(job, CancelReason::kClientGone);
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
  send_result(api, req, res, *job, s);
}

// POST /v1/jobs: 202 and the job document; the job runs on the pool.
void post_job(const ApiContext& api, const Request& req, Response& res, const std::string&) {
  submit(api, req, res, /*synchronous=*/false);
}

// POST /v1/parameterize: the same submission, answered with the result once the job is done.
void parameterize(const ApiContext& api, const Request& req, Response& res, const std::string&) {
  submit(api, req, res, /*synchronous=*/true);
}

void get_job(const ApiContext& api, const Request& req, Response& res, const std::string& id) {
  if (auto job = find_or_404(api.jobs, req, res, id)) send_json(res, 200, api.jobs.job_json(*job));
}

void list_jobs(const ApiContext& api, const Request& req, Response& res, const std::string&) {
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
  for (const auto& listed : api.jobs.list(status, after, limit, &more))
    items.push_back(api.jobs.job_json(*listed.job, listed.state));
  Json doc = {{"jobs", items}};
  doc["next_after"] = more && !items.empty() ? Json(items.back()["id"]) : Json(nullptr);
  send_json(res, 200, doc);
}

void delete_job(const ApiContext& api, const Request& req, Response& res,
                const std::string& id) {
  auto job = find_or_404(api.jobs, req, res, id);
  if (!job) return;
  if (api.jobs.cancel_or_delete(job)) {
    send_json(res, 202, api.jobs.job_json(*job));
  } else {
    res.status = 204;
  }
}

}  // namespace

std::vector<RouteSpec> job_routes() {
  return {
      {"GET", "/v1/jobs", list_jobs},
      {"POST", "/v1/jobs", post_job},
      {"GET", "/v1/jobs/{id}", get_job},
      {"DELETE", "/v1/jobs/{id}", delete_job},
      {"POST", "/v1/parameterize", parameterize},
  };
}

}  // namespace unfold::service
