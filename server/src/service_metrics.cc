#include "service_metrics.h"

#include <algorithm>
#include <sstream>

namespace unfold::service {

const std::vector<double> ServiceMetrics::kBounds = {0.01, 0.05, 0.1, 0.25, 0.5, 1,
                                                     2.5,  5,    10,  30,   60,  300};

void ServiceMetrics::count_request(int status) {
  std::lock_guard<std::mutex> lock(mu_);
  ++requests_by_status_[status];
}

void ServiceMetrics::count_rejected(const std::string& reason) {
  std::lock_guard<std::mutex> lock(mu_);
  ++rejected_by_reason_[reason];
}

void ServiceMetrics::observe_job(const std::string& outcome, double solve_seconds, long faces) {
  std::lock_guard<std::mutex> lock(mu_);
  ++jobs_finished_[outcome];
  if (outcome == "succeeded") {
    for (std::size_t i = 0; i < kBounds.size(); ++i) {
      if (solve_seconds <= kBounds[i]) ++solve_buckets_[i];
    }
    ++solve_count_;
    solve_sum_ += solve_seconds;
    faces_processed_ += static_cast<std::uint64_t>(faces);
  }
}

void ServiceMetrics::observe_job_memory(std::int64_t peak_bytes, std::size_t estimate_bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  ++memory_count_;
  memory_sum_ += static_cast<double>(peak_bytes);
  memory_max_ = std::max(memory_max_, peak_bytes);
  if (estimate_bytes > 0) {
    memory_over_estimate_ = std::max(
        memory_over_estimate_, static_cast<double>(peak_bytes) / static_cast<double>(estimate_bytes));
  }
}

std::string ServiceMetrics::Render(const std::map<std::string, long>& jobs_by_status,
                                   long queue_length, long busy_workers, long workers) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::ostringstream o;
  o << "# HELP unfold_jobs Jobs currently held, by status.\n# TYPE unfold_jobs gauge\n";
  for (const auto& [status, n] : jobs_by_status)
    o << "unfold_jobs{status=\"" << status << "\"} " << n << "\n";
  o << "# HELP unfold_jobs_finished_total Jobs that reached a final status.\n"
       "# TYPE unfold_jobs_finished_total counter\n";
  for (const char* s : {"succeeded", "failed", "canceled"}) {
    auto it = jobs_finished_.find(s);
    o << "unfold_jobs_finished_total{status=\"" << s << "\"} "
      << (it == jobs_finished_.end() ? 0 : it->second) << "\n";
  }
  o << "# HELP unfold_queue_length Jobs waiting for a worker.\n# TYPE unfold_queue_length gauge\n"
    << "unfold_queue_length " << queue_length << "\n";
  o << "# HELP unfold_workers Solver threads.\n# TYPE unfold_workers gauge\nunfold_workers "
    << workers << "\n";
  o << "# HELP unfold_workers_busy Solver threads running a job.\n# TYPE unfold_workers_busy "
       "gauge\n"
    << "unfold_workers_busy " << busy_workers << "\n";
  o << "# HELP unfold_solve_seconds Wall time of succeeded jobs (solve and encode).\n"
       "# TYPE unfold_solve_seconds histogram\n";
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    o << "unfold_solve_seconds_bucket{le=\"" << kBounds[i] << "\"} " << solve_buckets_[i] << "\n";
  }
  o << "unfold_solve_seconds_bucket{le=\"+Inf\"} " << solve_count_ << "\n"
    << "unfold_solve_seconds_sum " << solve_sum_ << "\n"
    << "unfold_solve_seconds_count " << solve_count_ << "\n";
  o << "# HELP unfold_faces_processed_total Faces of succeeded jobs.\n"
       "# TYPE unfold_faces_processed_total counter\nunfold_faces_processed_total "
    << faces_processed_ << "\n";
  o << "# HELP unfold_job_memory_peak_bytes Peak memory of finished jobs, counted by the "
       "allocator on their worker.\n# TYPE unfold_job_memory_peak_bytes summary\n"
    << "unfold_job_memory_peak_bytes_sum " << memory_sum_ << "\n"
    << "unfold_job_memory_peak_bytes_count " << memory_count_ << "\n";
  o << "# HELP unfold_job_memory_peak_bytes_max The largest of them.\n"
       "# TYPE unfold_job_memory_peak_bytes_max gauge\nunfold_job_memory_peak_bytes_max "
    << memory_max_ << "\n";
  o << "# HELP unfold_job_memory_peak_over_estimate_max The largest peak / estimate ratio (above "
       "1: the estimate was low).\n# TYPE unfold_job_memory_peak_over_estimate_max gauge\n"
       "unfold_job_memory_peak_over_estimate_max "
    << memory_over_estimate_ << "\n";
  o << "# HELP unfold_requests_rejected_total Requests refused before any work, by reason.\n"
       "# TYPE unfold_requests_rejected_total counter\n";
  for (const auto& [reason, n] : rejected_by_reason_) {
    o << "unfold_requests_rejected_total{reason=\"" << reason << "\"} " << n << "\n";
  }
  o << "# HELP unfold_http_requests_total HTTP responses, by status code.\n"
       "# TYPE unfold_http_requests_total counter\n";
  for (const auto& [code, n] : requests_by_status_) {
    o << "unfold_http_requests_total{code=\"" << code << "\"} " << n << "\n";
  }
  return o.str();
}

}  // namespace unfold::service
