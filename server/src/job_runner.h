// One job's run on a worker, the same for the in-process queue (jobs.cc) and the Redis Streams
// queue (redis_jobs.cc): it waits for the solve slot, solves with progress (the fraction, the
// cancel and the job timeout through the progress callback), encodes the default result and
// hands how it ended to `finish`, which records it wherever that service keeps its jobs.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>

#include "config.h"
#include "job.h"
#include "problem.h"

namespace unfold::service {

class JobRunner {
 public:
  // `finish(job, status, error, why)`: the job's final state (its result and stats are already
  // on the job when it succeeded); `why` is the log's reason.
  using Finish = std::function<void(Job& job, JobStatus status, std::optional<Problem> error,
                                    const char* why)>;
  JobRunner(const ServerConfig& config, Finish finish)
      : config_(config), finish_(std::move(finish)) {}
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  // Runs the job to its end; catches everything (a failing job only changes its own record).
  void run(Job& job);

 private:
  class SolveSlot;
  const ServerConfig& config_;
  const Finish finish_;
  // One solve at a time unless config_.concurrent_solves (see config.h).
  std::mutex slot_mu_;
  std::condition_variable slot_cv_;
  bool slot_busy_ = false;
};

}  // namespace unfold::service
