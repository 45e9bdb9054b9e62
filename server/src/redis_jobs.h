// --redis: replicas that share one queue on Redis Streams (docs/deployment.md, "Replicas on
// Redis"). The queue is one stream (<prefix>:jobs) with one consumer group (workers); each
// worker thread of each replica is a consumer. A job's entry is acknowledged only after its
// final state and result are stored; while it runs, its worker refreshes its claim, and an
// entry idle past --claim-timeout-s (its worker killed or its machine lost) is taken over by
// another worker (XAUTOCLAIM). The delivery count is the attempt; past --max-attempts the job
// fails as worker-lost.
//
// Keys (P = --redis-prefix):
//   P:jobs               stream of {job: id}, consumer group "workers"
//   P:job:ID             hash: the job's record (status, stage, progress, timestamps, attempts,
//                        cancel, input, error, stats, result: see redis_jobs.cc)
//   P:job:ID:input       hash: the upload (mesh, res:<name> parts)
//   P:job:ID:result      hash: default (the result bytes), uv, fmt:<format> (atlas, voxels)
//   P:job:ID:events      stream of record versions (SSE and synchronous waits block on it)
//   P:index, P:queued, P:finished   sorted sets: every job by creation, the queued ones by
//                        creation, the finished ones by finish time (eviction)
//   P:seq, P:result_bytes, P:idem:KEY, P:replicas (each replica's heartbeat)
// Every change of a record is one Lua script (EVAL), so that replicas never race on a status.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "jobs.h"
#include "redis_client.h"

namespace unfold::service {

class RedisJobService final : public JobService {
 public:
  // kInvalidArgument for a bad --redis URL. Redis need not be up: the service connects (and
  // reconnects) with backoff, unready until it answers.
  static StatusOr<std::unique_ptr<RedisJobService>> Open(const ServerConfig& config,
                                                         ServiceMetrics* metrics);
  ~RedisJobService() override;
  RedisJobService(const RedisJobService&) = delete;
  RedisJobService& operator=(const RedisJobService&) = delete;

  Submit submit(JobInput input, std::shared_ptr<Job>* job, const MeshUpload* upload) override;
  std::shared_ptr<Job> find(const std::string& id) const override;
  bool cancel_or_delete(const std::shared_ptr<Job>& job) override;
  bool cancel(const std::shared_ptr<Job>& job, CancelReason reason) override;
  std::vector<Listed> list(std::optional<JobStatus> status, const std::string& after,
                           std::size_t limit, bool* more) const override;
  JobState wait_change(const Job& job, std::uint64_t seen,
                       std::chrono::milliseconds timeout) const override;
  StatusOr<Result> result(const Job& job, const JobState& state,
                          const std::string& requested) const override;

  bool accepting() const override { return accepting_.load(); }
  std::optional<Problem> unready() const override;
  long queue_length() const override { return queued_.load(); }
  long busy_workers() const override { return busy_.load(); }
  int workers() const override { return static_cast<int>(threads_.size()); }
  std::map<std::string, long> count_by_status() const override;
  std::string render_metrics() const override;

  void begin_shutdown() override;
  void finish_shutdown(std::chrono::milliseconds grace) override;

 protected:
  int queue_position(const Job& job) const override;
  void extend_job_json(const Job& job, const JobState& state,
                       nlohmann::json* doc) const override;

 private:
  RedisJobService(const ServerConfig& config, ServiceMetrics* metrics, RedisUrl url);
  struct Running;
  std::string key(const std::string& name) const { return config_.redis_prefix + ":" + name; }
  std::string job_key(const std::string& id, const char* part = nullptr) const;
  // --max-jobs-kept and --max-results-mb (bytes) as script arguments.
  std::string cap_arg() const { return std::to_string(config_.max_jobs_kept); }
  std::string budget_arg() const {
    return std::to_string(static_cast<long long>(config_.max_results_mb * 1024.0 * 1024.0));
  }

  // Worker threads: take an entry (reclaimed or new), run it, acknowledge it.
  void worker_loop(int index);
  void process(RedisConnection& conn, int index, const std::string& consumer,
               const std::string& entry, const std::string& id, bool reclaimed);
  void finish_remote(Job& job, JobStatus status, std::optional<Problem> error, const char* why);
  void acknowledge(RedisConnection& conn, const std::string& entry);
  // Whether workers may take over idle entries now (see worker_loop).
  bool may_reclaim() const;
  // Progress, cancels and claims of the running jobs, every 100 ms.
  void keeper_loop();
  // Ping (readiness, round-trip time), this replica's heartbeat, the cached queue figures and
  // the TTL.
  void monitor_loop();
  void evict_expired(RedisConnection& conn);
  void remove(RedisConnection& conn, const std::string& id);
  long idle_workers(RedisConnection& conn) const;
  // The stored result's description (format, sizes, other formats), read again when the job's
  // snapshot predates its success.
  nlohmann::json result_meta(const Job& job) const;

  const ServerConfig config_;
  ServiceMetrics* const metrics_;
  const std::string replica_;
  mutable RedisPool pool_;
  JobRunner runner_;
  std::atomic<bool> accepting_{true};
  std::atomic<bool> taking_{true};     // workers take new entries
  std::atomic<bool> stopping_{false};  // threads end
  std::atomic<bool> up_{false};
  std::atomic<long> queued_{0}, pending_{0}, busy_{0};
  std::atomic<long> idle_workers_{0};  // idle worker threads of all replicas (heartbeats)
  std::atomic<long> reclaimed_total_{0}, attempts_total_{0}, worker_lost_total_{0};
  std::atomic<long long> rtt_us_{0};
  std::atomic<long long> up_since_{0};  // steady clock ticks when Redis last came up


  std::mutex mu_;
  std::condition_variable stop_cv_;
  std::condition_variable idle_cv_;
  std::map<int, std::shared_ptr<Running>> running_;  // by worker index
  std::vector<std::thread> threads_;
  std::thread keeper_, monitor_;
};

}  // namespace unfold::service
