// A succeeded job's outputs: GET /v1/jobs/{id}/result (the mesh, in the format asked for),
// GET /v1/jobs/{id}/stats and GET /v1/jobs/{id}/uv.png (a picture of the UV layout).
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "mesh_codec.h"
#include "routes/respond.h"
#include "routes/routes.h"
#include "unfold/uvimage/uv_image.h"  // no Eigen: safe beside httplib

namespace unfold::service {
namespace {

// The 409 of a job that has no result (yet, or ever).
void send_not_succeeded(const Request& req, Response& res, const std::string& id,
                        const JobState& s, const char* title) {
  Problem p =
      MakeProblem(409, "job-not-succeeded", title,
                  std::string("the job is ") + JobStatusName(s.status) +
                      (IsFinal(s.status) ? "" : "; poll /v1/jobs/" + id + " until it succeeds"));
  p.extensions["job_status"] = JobStatusName(s.status);
  if (s.error) p.extensions["job_error"] = s.error->ToJson();
  send_problem(req, res, p);
}

void send_bad_parameter(const Request& req, Response& res, const std::string& key,
                        const std::string& detail) {
  Problem p = MakeProblem(400, "invalid-parameter", "Invalid parameter", detail);
  p.extensions["key"] = key;
  send_problem(req, res, p);
}

void job_result(const ApiContext& api, const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(api.jobs, req, res, id);
  if (!job) return;
  const JobState s = job->state();
  if (s.status != JobStatus::kSucceeded) {
    send_not_succeeded(req, res, id, s, "No result");
    return;
  }
  send_result(api, req, res, *job, s);
}

// ?size= (16..4096, default 1024) and ?color= (chart, angle, area, stretch; default chart) into
// *out; false with the 400 sent.
bool uv_png_options(const Request& req, Response& res, uvimage::UvImageOptions* out) {
  if (req.has_param("size")) {
    const std::string t = req.get_param_value("size");
    long n = -1;
    if (!t.empty() && t.size() <= 5 && t.find_first_not_of("0123456789") == std::string::npos) {
      n = std::stol(t);
    }
    if (n < uvimage::kMinUvImageSize || n > uvimage::kMaxUvImageSize) {
      send_bad_parameter(req, res, "size",
                         "size: expected a whole number of pixels from " +
                             std::to_string(uvimage::kMinUvImageSize) + " to " +
                             std::to_string(uvimage::kMaxUvImageSize) + ", got '" + t + "'");
      return false;
    }
    out->size = static_cast<int>(n);
  }
  if (req.has_param("color")) {
    const std::string t = req.get_param_value("color");
    const std::optional<uvimage::UvColor> color = uvimage::UvColorFromName(t);
    if (!color) {
      send_bad_parameter(req, res, "color",
                         "color: expected one of " + uvimage::UvColorNames() + ", got '" + t + "'");
      return false;
    }
    out->color = *color;
  }
  return true;
}

// The UV layout drawn from the job's OBJ result (the bytes GET .../result?format=obj gives, so
// `unfold --uv-png` draws the same picture from the same input).
void job_uv_png(const ApiContext& api, const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(api.jobs, req, res, id);
  if (!job) return;
  uvimage::UvImageOptions options;
  if (!uv_png_options(req, res, &options)) return;
  const JobState s = job->state();
  if (s.status != JobStatus::kSucceeded) {
    send_not_succeeded(req, res, id, s, "No result");
    return;
  }
  StatusOr<JobService::Result> result = api.jobs.result(*job, s, "obj");
  if (!result.ok()) {
    // A result with nothing to draw (a glTF asset none of whose primitives was parameterized) is
    // the request's problem (422); anything else ours.
    Problem p = StatusProblem(result.status());
    if (result.status().code() != StatusCode::kInvalidArgument) p.status = 500;
    send_problem(req, res, p);
    return;
  }
  StatusOr<std::string> png = uvimage::render_uv_png(result->asset->bytes, options);
  if (!png.ok()) {
    Problem p = StatusProblem(png.status());
    p.status = 500;
    send_problem(req, res, p);
    return;
  }
  const std::string etag = body_etag(*png);
  res.set_header("ETag", etag);
  if (req.has_header("If-None-Match") && req.get_header_value("If-None-Match") == etag) {
    res.status = 304;
    return;
  }
  res.status = 200;
  res.set_content(*png, "image/png");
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
      {"GET", "/v1/jobs/{id}/uv.png", job_uv_png},
  };
}

void send_result(const ApiContext& api, const Request& req, Response& res, const Job& job,
                 const JobState& s) {
  const std::string requested = req.has_param("format") ? req.get_param_value("format") : "";
  StatusOr<JobService::Result> result = api.jobs.result(job, s, requested);
  if (!result.ok()) {
    const StatusCode code = result.status().code();
    if (code == StatusCode::kUnsupported) {
      send_bad_parameter(req, res, "format", result.status().message());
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
