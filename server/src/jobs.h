// Jobs and the solver pool: a bounded queue feeding a fixed set of std::thread workers,
// separate from the HTTP connection threads. A job's life: queued -> running (stages
// validating, structure, initializing, solving, metrics, encoding) -> succeeded | failed |
// canceled. Workers catch everything: no exception leaves a worker, and a failing job only ever
// changes its own record.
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
#include "mesh_codec.h"
#include "problem.h"
#include "service_metrics.h"
#include "unfold/parameterize.h"

namespace unfold::service {

enum class JobStatus { kQueued, kRunning, kSucceeded, kFailed, kCanceled };
const char* JobStatusName(JobStatus status);
bool IsFinal(JobStatus status);
// nullopt for a name that is none of queued, running, succeeded, failed, canceled.
std::optional<JobStatus> JobStatusFromName(const std::string& name);

enum class CancelReason : int { kNone, kUser, kTimeout, kShutdown, kClientGone };

// What a job was asked to do; fixed once the job exists.
struct JobInput {
  DecodedMesh mesh;
  SolveOptions options;             // parse_solve_options of the options document
  std::string options_text;         // the options as sent ("" = none), kept by --data-dir
  std::size_t upload_bytes = 0;
  std::string idempotency_key;   // "" when none
  std::size_t payload_hash = 0;  // of the mesh bytes and options, for the idempotency key
  bool synchronous = false;      // POST /v1/parameterize: removed once answered
  std::size_t memory_estimate_bytes = 0;  // estimate_job_memory of the decoded mesh
  std::int64_t decode_peak_bytes = -1;    // counted during the decode (-1: not counted)
};

using Clock = std::chrono::system_clock;

// A consistent copy of a job's mutable state.
struct JobState {
  JobStatus status = JobStatus::kQueued;
  std::string stage;  // while running
  int iteration = 0;
  double energy = 0;
  double fraction = 0;
  Clock::time_point created, started, finished;
  std::optional<Problem> error;                // failed / canceled
  nlohmann::json stats;                        // succeeded: stats_to_json / unwrap stats
  std::shared_ptr<const EncodedAsset> result;  // succeeded: the default-format result
  std::shared_ptr<const SolvedMesh> solved;    // succeeded: for results in other formats
  std::int64_t memory_peak_bytes = -1;  // finished: counted on the worker (alloc_counter.h)
  std::uint64_t version = 0;  // bumped on every change
};

class Job {
 public:
  Job(std::string id, JobInput input);
  const std::string& id() const { return id_; }
  const JobInput& input() const { return input_; }

  JobState state() const;
  // What eviction and listing read, without copying the stats and results (state() does).
  struct Brief {
    JobStatus status = JobStatus::kQueued;
    Clock::time_point finished;
    std::size_t result_bytes = 0;  // the default result and the other formats held encoded
  };
  Brief brief() const;
  // Blocks until the state's version differs from `seen`, the job is final, or `timeout`.
  JobState wait_change(std::uint64_t seen, std::chrono::milliseconds timeout) const;
  // Records the first cancel reason; later ones are ignored. True if this call set it.
  bool request_cancel(CancelReason reason);
  CancelReason cancel_reason() const { return static_cast<CancelReason>(cancel_.load()); }

  // Mutators for the service: apply `f` to the state under the lock, bump version, notify.
  template <class F>
  void update(F&& f) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      f(state_);
      ++state_.version;
    }
    cv_.notify_all();
  }

 private:
  const std::string id_;
  const JobInput input_;
  std::atomic<int> cancel_{0};
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  JobState state_;
};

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
  Submit submit_locked(JobInput input, std::shared_ptr<Job>* job, const MeshUpload* upload);
  void restore();
  void restore_one(StoredJob& stored, int* requeued, int* finished);
  void persist_final(const Job& job);
  bool persisted(const Job& job) const { return store_ && !job.input().synchronous; }
  void worker_loop();
  void janitor_loop();
  void run_job(Job& job);
  void finish_job(Job& job, JobStatus status, std::optional<Problem> error, const char* why);
  int queue_position(const Job& job) const;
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
