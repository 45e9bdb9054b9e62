// Jobs and the solver pool. JobService is what the HTTP edge sees; two services implement it:
//   LocalJobService (the default): a bounded in-process queue feeding a fixed set of
//     std::thread workers, separate from the HTTP connection threads, its jobs in memory and
//     optionally in a --data-dir (job_store.h):
//       jobs.cc           submitting, finding, canceling, listing, the workers and shutdown
//       job_retention.cc  which jobs are kept: eviction (TTL, count and bytes caps), the
//                         --data-dir store loaded at start and written when a job is final
//   RedisJobService (--redis, redis_jobs.h): the queue, the records, the inputs, the results and
//     the progress events on Redis Streams, shared by any number of api and worker replicas.
// Both run a job with the same JobRunner (job_runner.h). Workers catch everything: no exception
// leaves a worker, and a failing job only ever changes its own record.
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
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "config.h"
#include "job.h"
#include "job_runner.h"
#include "mesh_codec.h"
#include "service_metrics.h"

namespace unfold::service {

class JobStore;
struct StoredJob;

// Thrown by a service whose backing store cannot be reached (Redis down): the HTTP edge answers
// 503 with Retry-After, whichever route was running.
class BackendUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What the routes use. Jobs are handed out as Job objects: the live job of an in-process
// service, or a snapshot of the shared record read for this request (Redis).
class JobService {
 public:
  virtual ~JobService() = default;

  enum class Submit {
    kAccepted,
    kExisting,
    kQueueFull,
    kShuttingDown,
    kIdempotencyConflict,
    kStorageFailed
  };
  // Queues a new job (or finds the one of the same idempotency key and payload) into *job.
  // `upload`: the request's mesh, stored (--data-dir, Redis) before the job is queued.
  virtual Submit submit(JobInput input, std::shared_ptr<Job>* job,
                        const MeshUpload* upload) = 0;

  virtual std::shared_ptr<Job> find(const std::string& id) const = 0;
  // Cancels a queued or running job; true when it was not final (the caller answers 202).
  // A final job is removed instead (false).
  virtual bool cancel_or_delete(const std::shared_ptr<Job>& job) = 0;
  // Cancels a queued or running job for `reason`; false (and nothing done) for a final one.
  virtual bool cancel(const std::shared_ptr<Job>& job, CancelReason reason) = 0;

  // Jobs in creation order, after the job `after` ("" = from the first), at most `limit`, each
  // with its state as it was at one moment.
  struct Listed {
    std::shared_ptr<Job> job;
    JobState state;
  };
  virtual std::vector<Listed> list(std::optional<JobStatus> status, const std::string& after,
                                   std::size_t limit, bool* more) const = 0;

  // Blocks until the job's state version differs from `seen`, the job is final, or `timeout`;
  // returns the state then.
  virtual JobState wait_change(const Job& job, std::uint64_t seen,
                               std::chrono::milliseconds timeout) const = 0;

  // A succeeded job's result in the format `requested` ("" = the job's own). kUnsupported for
  // a format this input has no writer for, kInvalidArgument for one this result cannot be
  // written in.
  struct Result {
    std::shared_ptr<const EncodedAsset> asset;
    int parameterized_primitives = -1;  // glTF input: primitives given new UVs (-1: not glTF)
  };
  virtual StatusOr<Result> result(const Job& job, const JobState& state,
                                  const std::string& requested) const;

  // The job document (GET /v1/jobs/{id}).
  nlohmann::json job_json(const Job& job) const { return job_json(job, job.state()); }
  nlohmann::json job_json(const Job& job, const JobState& state) const;

  virtual bool accepting() const = 0;
  // Why this replica should get no traffic now (beyond draining), or nullopt when ready.
  virtual std::optional<Problem> unready() const { return std::nullopt; }
  virtual long queue_length() const = 0;
  virtual long busy_workers() const = 0;
  virtual int workers() const = 0;
  virtual std::map<std::string, long> count_by_status() const = 0;
  // Metrics of this service beyond ServiceMetrics' (Prometheus text, "" for none).
  virtual std::string render_metrics() const { return std::string(); }

  // SIGTERM: refuse new jobs and cancel the queued ones.
  virtual void begin_shutdown() = 0;
  // Gives running jobs `grace` to finish, cancels the rest, joins the workers.
  virtual void finish_shutdown(std::chrono::milliseconds grace) = 0;

 protected:
  // The job's place in the queue (0 = next), -1 when it is not queued.
  virtual int queue_position(const Job& job) const = 0;
  // Fields a service adds to the job document.
  virtual void extend_job_json(const Job&, const JobState&, nlohmann::json*) const {}
};

// The in-process service (the default).
class LocalJobService final : public JobService {
 public:
  // `store` (may be null): --data-dir. Its jobs are loaded first: finished ones kept, queued and
  // running ones queued again.
  LocalJobService(const ServerConfig& config, ServiceMetrics* metrics,
                  std::unique_ptr<JobStore> store = nullptr);
  ~LocalJobService() override;
  LocalJobService(const LocalJobService&) = delete;
  LocalJobService& operator=(const LocalJobService&) = delete;

  Submit submit(JobInput input, std::shared_ptr<Job>* job, const MeshUpload* upload) override;
  std::shared_ptr<Job> find(const std::string& id) const override;
  bool cancel_or_delete(const std::shared_ptr<Job>& job) override;
  bool cancel(const std::shared_ptr<Job>& job, CancelReason reason) override;
  void remove(const std::string& id);
  // The states are taken under the lock that eviction holds, so that a listing never shows
  // more finished jobs than --max-jobs-kept.
  std::vector<Listed> list(std::optional<JobStatus> status, const std::string& after,
                           std::size_t limit, bool* more) const override;
  JobState wait_change(const Job& job, std::uint64_t seen,
                       std::chrono::milliseconds timeout) const override {
    return job.wait_change(seen, timeout);
  }

  bool accepting() const override { return accepting_.load(); }
  long queue_length() const override;
  long busy_workers() const override;
  int workers() const override { return static_cast<int>(threads_.size()); }
  std::map<std::string, long> count_by_status() const override;

  void begin_shutdown() override;
  void finish_shutdown(std::chrono::milliseconds grace) override;

 protected:
  int queue_position(const Job& job) const override;

 private:
  // jobs.cc
  Submit submit_locked(JobInput input, std::shared_ptr<Job>* job, const MeshUpload* upload);
  void worker_loop();
  void finish_job(Job& job, JobStatus status, std::optional<Problem> error, const char* why);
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
  JobRunner runner_;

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

// A job's input rebuilt from its stored upload and options (--data-dir, Redis): the same
// options parse and decode as a request's, so the same bytes come out. The problem when the
// options or the mesh no longer parse (input->mesh.format is then "unknown").
std::optional<Problem> rebuild_input(const MeshUpload& upload, const std::string& options_text,
                                     JobInput* input);

// 128 random bits from the kernel, as "j" and 32 hex digits.
std::string new_job_id();

}  // namespace unfold::service
