// Counters behind GET /metrics (Prometheus text exposition format 0.0.4).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace unfold::service {

class ServiceMetrics {
 public:
  void count_request(int status);
  void count_rejected(const std::string& reason);  // "too_large", "queue_full", "chunked", ...
  void observe_job(const std::string& outcome, double solve_seconds, long faces);
  // A finished job's counted peak memory (alloc_counter.h) and its estimate.
  void observe_job_memory(std::int64_t peak_bytes, std::size_t estimate_bytes);

  // Gauges are read at scrape time: jobs by status, queue length, busy workers.
  std::string Render(const std::map<std::string, long>& jobs_by_status, long queue_length,
                     long busy_workers, long workers) const;

 private:
  mutable std::mutex mu_;
  std::map<int, std::uint64_t> requests_by_status_;
  std::map<std::string, std::uint64_t> rejected_by_reason_;
  std::map<std::string, std::uint64_t> jobs_finished_;
  std::vector<std::uint64_t> solve_buckets_ = std::vector<std::uint64_t>(kBounds.size(), 0);
  std::uint64_t solve_count_ = 0;
  double solve_sum_ = 0;
  std::uint64_t faces_processed_ = 0;
  std::uint64_t memory_count_ = 0;
  double memory_sum_ = 0;
  std::int64_t memory_max_ = 0;
  double memory_over_estimate_ = 0;  // the largest peak / estimate seen
  static const std::vector<double> kBounds;
};

}  // namespace unfold::service
