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
  send_result(req, res, *job, s);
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

void send_result(const Request& req, Response& res, const Job& job, const JobState& s) {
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

}  // namespace unfold::service
