// What every route sends: JSON documents and RFC 9457 problems, the rejections counted in
// /metrics, and the 404 of an unknown job. Includes httplib: never include Eigen beside it
// (httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers).
#pragma once

#include <httplib.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "jobs.h"
#include "problem.h"
#include "service_metrics.h"

namespace unfold::service {

constexpr const char* kProblemJson = "application/problem+json";
constexpr const char* kJson = "application/json";

// Compact JSON; invalid UTF-8 replaced rather than thrown on.
std::string dump(const nlohmann::json& doc);
void send_json(httplib::Response& res, int status, const nlohmann::json& doc);
// The problem with the request's path as its instance.
void send_problem(const httplib::Request& req, httplib::Response& res, const Problem& p);
// A refused request: counted under `reason` (unfold_http_rejected_total), then sent.
void reject(ServiceMetrics& metrics, const httplib::Request& req, httplib::Response& res,
            const std::string& reason, const Problem& p);
// A strong validator of a body made at run time (the quoted FNV-1a hash, 64 bits): the ETag of
// a uv.png picture and of /ui/config.json.
std::string body_etag(std::string_view bytes);
// The job `id`, or null with a 404 sent.
std::shared_ptr<Job> find_or_404(const JobService& jobs, const httplib::Request& req,
                                 httplib::Response& res, const std::string& id);

}  // namespace unfold::service
