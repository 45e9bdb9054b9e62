// A succeeded job's outputs: GET /v1/jobs/{id}/result (the mesh, in the format asked for) and
// GET /v1/jobs/{id}/stats.
#include <memory>
#include <string>

#include "mesh_codec.h"
#include "routes/respond.h"
#include "routes/routes.h"

namespace unfold::service {
namespace {

void job_result(const ApiContext& api, const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(api.jobs, req, res, id);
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
  send_result(api, req, res, *job, s);
}

void job_stats(const ApiContext& api, const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(api.jobs, req, res, id);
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

}  // namespace

std::vector<RouteSpec> result_routes() {
  return {
      {"GET", "/v1/jobs/{id}/result", job_result},
      {"GET", "/v1/jobs/{id}/stats", job_stats},
  };
}

void send_result(const ApiContext& api, const Request& req, Response& res, const Job& job,
                 const JobState& s) {
  const std::string requested = req.has_param("format") ? req.get_param_value("format") : "";
  StatusOr<JobService::Result> result = api.jobs.result(job, s, requested);
  if (!result.ok()) {
    const StatusCode code = result.status().code();
    if (code == StatusCode::kUnsupported) {
      Problem p =
          MakeProblem(400, "invalid-parameter", "Invalid parameter", result.status().message());
      p.extensions["key"] = "format";
      send_problem(req, res, p);
      return;
    }
    // A conversion this result cannot make is the request's problem (422); anything else ours.
    Problem p = StatusProblem(result.status());
    if (code != StatusCode::kInvalidArgument) p.status = 500;
    send_problem(req, res, p);
    return;
  }
  const EncodedAsset& asset = *result->asset;
  res.status = 200;
  if (result->parameterized_primitives >= 0) {
    // glTF: how much of the asset got new UVs (the rest passed through, reasons in the stats).
    res.set_header("Unfold-Parameterized-Primitives",
                   std::to_string(result->parameterized_primitives));
  }
  res.set_header("Content-Disposition",
                 "attachment; filename=\"" + job.id() + "." + asset.format + "\"");
  res.set_content(asset.bytes, asset.content_type.c_str());
}

}  // namespace unfold::service
