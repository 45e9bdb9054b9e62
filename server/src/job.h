// A job: what it was asked to do (JobInput, fixed), and its state (JobState), changed only
// through Job::update under the job's own lock so that readers (polls, listings, event streams)
// always see one consistent copy. Its life: queued -> running (stages validating, structure,
// initializing, solving, metrics, encoding) -> succeeded | failed | canceled.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "mesh_codec.h"
#include "problem.h"
#include "unfold/parameterize.h"

namespace unfold::service {

enum class JobStatus { kQueued, kRunning, kSucceeded, kFailed, kCanceled };
const char* JobStatusName(JobStatus status);
bool IsFinal(JobStatus status);
// nullopt for a name that is none of queued, running, succeeded, failed, canceled.
std::optional<JobStatus> JobStatusFromName(const std::string& name);

// kSuperseded (Redis): another worker took the job over while this one could not reach Redis;
// this run's outcome is dropped.
enum class CancelReason : int { kNone, kUser, kTimeout, kShutdown, kClientGone, kSuperseded };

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
  // An atlas's counts (Progress::charts_done ..; 0 for a single disc).
  int charts_done = 0, charts_queued = 0;
  long long faces_done = 0, faces_total = 0;
  Clock::time_point created, started, finished;
  std::optional<Problem> error;                // failed / canceled
  nlohmann::json stats;                        // succeeded: stats_to_json / unwrap stats
  std::shared_ptr<const EncodedAsset> result;  // succeeded: the default-format result
  std::shared_ptr<const SolvedMesh> solved;    // succeeded: for results in other formats
  std::int64_t memory_peak_bytes = -1;  // finished: counted on the worker (alloc_counter.h)
  int attempts = 0;  // Redis: the runs a worker started (a lost worker's job runs again)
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

inline double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace unfold::service
