// Jobs and the solver pool: a bounded queue feeding a fixed set of std::thread workers,
// separate from the HTTP connection threads (the job itself: job.h). Workers catch everything:
// no exception leaves a worker, and a failing job only ever changes its own record.
//   jobs.cc           submitting, finding, canceling, listing, the job document, the workers
//                     and shutdown
//   job_runner.cc     one job's run on a worker: the solve slot, progress, timeout, encoding
//   job_retention.cc  which jobs are kept: eviction (TTL, count and bytes caps), the --data-dir
//                     store loaded at start and written when a job is final
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "config.h"
#include "job.h"
#include "mesh_codec.h"
#include "service_metrics.h"

namespace unfold::service {

class JobStore;
struct StoredJob;

class JobService {
 public:
  // `store` (may be null): --data-dir. Its jobs are loaded first: finished ones kept, queued and
  // running ones queued again.
  JobService(const ServerConfig& config, ServiceMetrics* metrics,
             std::unique_ptr<JobStore> store = nullptr);
  ~JobService();
  JobService(const JobService&) = delete;
  JobService& operator=(const JobService&) = delete;

  enum class Submit {
    kAccepted,
    kExisting,
    kQueueFull,
    kShuttingDown,
    kIdempotencyConflict,
    kStorageFailed
  };
  // Queues a new job (or finds the one of the same idempotency key and payload) into *job.
  // `upload`: the request's mesh, written to the --data-dir store before the job is queued.
  Submit submit(JobInput input, std::shared_ptr<Job>* job, const MeshUpload* upload = nullptr);

  std::shared_ptr<Job> find(const std::string& id) const;
  // Cancels a queued or running job; true when it was not final (the caller answers 202).
  // A final job is removed instead (false).
  bool cancel_or_delete(const std::shared_ptr<Job>& job);
  // Cancels a queued or running job for `reason`; false (and nothing done) for a final one.
  bool cancel(const std::shared_ptr<Job>& job, CancelReason reason);
  void remove(const std::string& id);

  // Jobs in creation order, after the job `after` ("" = from the first), at most `limit`, each
  // with its state as it was at one moment for all of them (taken under the lock that eviction
  // holds, so that a listing never shows more finished jobs than --max-jobs-kept).
  struct Listed {
    std::shared_ptr<Job> job;
    JobState state;
  };
  std::vector<Listed> list(std::optional<JobStatus> status, const std::string& after,
                           std::size_t limit, bool* more) const;

  // The job document (GET /v1/jobs/{id}).
  nlohmann::json job_json(const Job& job) const;
  nlohmann::json job_json(const Job& job, const JobState& state) const;

  bool accepting() const { return accepting_.load(); }
  long queue_length() const;
  long busy_workers() const;
  int workers() const { return static_cast<int>(threads_.size()); }
  std::map<std::string, long> count_by_status() const;

  // SIGTERM: refuse new jobs and cancel the queued ones.
  void begin_shutdown();
  // Gives running jobs `grace` to finish, cancels the rest, joins the workers.
  void finish_shutdown(std::chrono::milliseconds grace);

 private:
  // jobs.cc
  Submit submit_locked(JobInput input, std::shared_ptr<Job>* job, const MeshUpload* upload);
  void worker_loop();
  void finish_job(Job& job, JobStatus status, std::optional<Problem> error, const char* why);
  int queue_position(const Job& job) const;
  // job_runner.cc
  void run_job(Job& job);
  // job_retention.cc
  void restore();
  void restore_one(StoredJob& stored, int* requeued, int* finished);
  void persist_final(const Job& job);
  bool persisted(const Job& job) const { return store_ && !job.input().synchronous; }
  void janitor_loop();
  // Evicts expired and excess finished jobs; `reserve` slots of max_jobs_kept are kept free.
  void evict_locked(Clock::time_point now, std::size_t reserve = 0);

  const ServerConfig config_;
  ServiceMetrics* const metrics_;
  std::unique_ptr<JobStore> store_;
  std::atomic<bool> accepting_{true};

  class SolveSlot;
  // One solve at a time unless config_.concurrent_solves (see config.h).
  std::mutex slot_mu_;
  std::condition_variable slot_cv_;
  bool slot_busy_ = false;
  mutable std::mutex mu_;
  std::condition_variable work_cv_;  // queue non-empty or stopping
  std::condition_variable idle_cv_;  // a worker finished a job
  std::condition_variable janitor_cv_;
  bool stopping_ = false;
  std::deque<std::shared_ptr<Job>> queue_;
  long busy_ = 0;
  std::uint64_t next_seq_ = 0;
  std::map<std::uint64_t, std::shared_ptr<Job>> jobs_;  // by creation order
  std::unordered_map<std::string, std::uint64_t> by_id_;
  std::unordered_map<std::string, std::string> idempotency_;  // key -> job id
  std::vector<std::thread> threads_;
  std::thread janitor_;
};

}  // namespace unfold::service
