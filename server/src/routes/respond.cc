#include "routes/respond.h"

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

}  // namespace unfold::service
