#include "routes/respond.h"

#include <cstdint>
#include <cstdio>

namespace unfold::service {

std::string dump(const nlohmann::json& doc) {
  return doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void send_json(httplib::Response& res, int status, const nlohmann::json& doc) {
  res.status = status;
  res.set_content(dump(doc), kJson);
}

void send_problem(const httplib::Request& req, httplib::Response& res, const Problem& p) {
  res.status = p.status;
  res.set_content(dump(p.ToJson(req.path)), kProblemJson);
}

void reject(ServiceMetrics& metrics, const httplib::Request& req, httplib::Response& res,
            const std::string& reason, const Problem& p) {
  metrics.count_rejected(reason);
  send_problem(req, res, p);
}

std::shared_ptr<Job> find_or_404(const JobService& jobs, const httplib::Request& req,
                                 httplib::Response& res, const std::string& id) {
  auto job = jobs.find(id);
  if (!job) {
    send_problem(req, res,
                 MakeProblem(404, "job-not-found", "Job not found",
                             "no job '" + id + "' (it may have expired)"));
  }
  return job;
}

std::string body_etag(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  char text[24];
  std::snprintf(text, sizeof text, "\"%016llx\"", static_cast<unsigned long long>(h));
  return text;
}

}  // namespace unfold::service
