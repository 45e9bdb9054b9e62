#include "jobs.h"

#include <algorithm>
#include <cerrno>
#include <stdexcept>

#include <sys/random.h>

#include "unfold/platform/blas_threads.h"
#include "job_store.h"
#include "log.h"

namespace unfold::service {
// 128 bits from the kernel's CSPRNG: ids are capabilities (whoever knows one can read or
// delete the job when no token is set), so they must not be predictable.
std::string new_job_id() {
  unsigned char bytes[16];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n > 0) {
      got += static_cast<std::size_t>(n);
    } else if (errno != EINTR) {
      throw std::runtime_error("getrandom failed");  // caught by the HTTP edge: a 500
    }
  }
  static const char* hex = "0123456789abcdef";
  std::string id = "j";
  for (unsigned char b : bytes) {
    id += hex[b >> 4];
    id += hex[b & 15];
  }
  return id;
}

LocalJobService::LocalJobService(const ServerConfig& config, ServiceMetrics* metrics,
                                 std::unique_ptr<JobStore> store)
    : config_(config),
      metrics_(metrics),
      store_(std::move(store)),
      runner_(config_, [this](Job& job, JobStatus status, std::optional<Problem> error,
                              const char* why) { finish_job(job, status, std::move(error), why); }) {
  if (store_) restore();
  const int n = config_.worker_count();
  threads_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { worker_loop(); });
  janitor_ = std::thread([this] { janitor_loop(); });
}

LocalJobService::~LocalJobService() {
  begin_shutdown();
  finish_shutdown(std::chrono::milliseconds(0));
}

JobService::Submit LocalJobService::submit(JobInput input, std::shared_ptr<Job>* job,
                                      const MeshUpload* upload) {
  const Submit result = submit_locked(std::move(input), job, upload);
  if (result == Submit::kAccepted) {
    log_line("info", "job queued",
             {{"job", (*job)->id()},
              {"format", (*job)->input().mesh.format},
              {"faces", (*job)->input().mesh.faces},
              {"bytes", (*job)->input().upload_bytes}});
  }
  return result;
}

JobService::Submit LocalJobService::submit_locked(JobInput input, std::shared_ptr<Job>* job,
                                             const MeshUpload* upload) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!accepting_ || stopping_) return Submit::kShuttingDown;
  if (!input.idempotency_key.empty()) {
    auto it = idempotency_.find(input.idempotency_key);
    if (it != idempotency_.end()) {
      auto seq = by_id_.find(it->second);
      if (seq != by_id_.end()) {
        const std::shared_ptr<Job>& existing = jobs_.at(seq->second);
        if (existing->input().payload_hash != input.payload_hash)
          return Submit::kIdempotencyConflict;
        *job = existing;
        return Submit::kExisting;
      }
      idempotency_.erase(it);
    }
  }
  // Workers that are idle take a job at once; beyond them the queue holds config_.queue jobs.
  const long idle = static_cast<long>(threads_.size()) - busy_;
  if (static_cast<long>(queue_.size()) >= std::max(0L, idle) + config_.queue)
    return Submit::kQueueFull;
  const std::string key = input.idempotency_key;
  auto created = std::make_shared<Job>(new_job_id(), std::move(input));
  if (persisted(*created)) {
    // On disk before it is accepted: a 202 means the job survives a crash from here on.
    const JobInput& in = created->input();
    const Status st = upload == nullptr
                          ? InvalidArgument("no upload to store")
                          : store_->save_accepted(created->id(), *upload, in.options_text,
                                                  in.options.preset, in.idempotency_key,
                                                  in.payload_hash,
                                                  created->state().created);
    if (!st.ok()) {
      log_line("error", "data-dir: cannot save job",
               {{"job", created->id()}, {"error", st.message()}});
      store_->remove(created->id());
      return Submit::kStorageFailed;
    }
  }
  const std::uint64_t seq = next_seq_++;
  jobs_[seq] = created;
  by_id_[created->id()] = seq;
  if (!key.empty()) idempotency_[key] = created->id();
  queue_.push_back(created);
  work_cv_.notify_one();
  *job = created;
  return Submit::kAccepted;
}

std::shared_ptr<Job> LocalJobService::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : jobs_.at(it->second);
}

bool LocalJobService::cancel_or_delete(const std::shared_ptr<Job>& job) {
  if (cancel(job, CancelReason::kUser)) return true;
  remove(job->id());
  return false;
}

bool LocalJobService::cancel(const std::shared_ptr<Job>& job, CancelReason reason) {
  bool was_queued = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = std::find(queue_.begin(), queue_.end(), job);
    if (it != queue_.end()) {
      queue_.erase(it);
      was_queued = true;
    }
  }
  if (was_queued) {
    job->request_cancel(reason);
    finish_job(*job, JobStatus::kCanceled,
               MakeProblem(409, "canceled", "Job canceled",
                           reason == CancelReason::kUser
                               ? "canceled by DELETE while queued"
                               : "canceled while queued: the synchronous request's client left"),
               "canceled");
    return true;
  }
  if (IsFinal(job->state().status)) return false;
  job->request_cancel(reason);  // a running job: the progress callback stops the solver
  return true;
}

void LocalJobService::remove(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = by_id_.find(id);
  if (it == by_id_.end()) return;
  jobs_.erase(it->second);
  by_id_.erase(it);
  if (store_) store_->remove(id);
}

std::vector<JobService::Listed> LocalJobService::list(std::optional<JobStatus> status,
                                                 const std::string& after, std::size_t limit,
                                                 bool* more) const {
  std::vector<Listed> out;
  *more = false;
  std::lock_guard<std::mutex> lock(mu_);
  auto begin = jobs_.begin();
  if (!after.empty()) {
    auto it = by_id_.find(after);
    begin = it == by_id_.end() ? jobs_.end() : jobs_.upper_bound(it->second);
  }
  for (auto it = begin; it != jobs_.end(); ++it) {
    const std::shared_ptr<Job>& job = it->second;
    if (job->input().synchronous) continue;
    if (status && job->brief().status != *status) continue;
    if (out.size() == limit) {
      *more = true;
      break;
    }
    JobState state = job->state();
    // A job that left the status between the two reads (queued to running happens outside
    // this lock) is not listed under it.
    if (status && state.status != *status) continue;
    out.push_back({job, std::move(state)});
  }
  return out;
}

int LocalJobService::queue_position(const Job& job) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (std::size_t i = 0; i < queue_.size(); ++i) {
    if (queue_[i].get() == &job) return static_cast<int>(i);
  }
  return -1;
}

nlohmann::json JobService::job_json(const Job& job, const JobState& s) const {
  using nlohmann::json;
  const std::string self = "/v1/jobs/" + job.id();
  json doc = {
      {"id", job.id()},
      {"status", JobStatusName(s.status)},
      {"created_at", format_time(s.created)},
      {"input",
       {{"format", job.input().mesh.format},
        {"bytes", job.input().upload_bytes},
        {"faces", job.input().mesh.faces},
        {"vertices", job.input().mesh.vertices}}},
      {"links", {{"self", self}, {"result", self + "/result"}, {"stats", self + "/stats"}}}};
  doc["stage"] = s.status == JobStatus::kRunning ? json(s.stage) : json(nullptr);
  const double fraction = s.status == JobStatus::kSucceeded ? 1.0 : s.fraction;
  // The time left at the pace so far (the CLI's progress line): running jobs only.
  double eta = -1;
  if (s.status == JobStatus::kRunning && s.started != Clock::time_point{})
    eta = estimate_seconds_left(fraction, std::chrono::duration<double>(Clock::now() - s.started).count());
  doc["progress"] = {{"fraction", fraction},
                     {"eta_s", eta >= 0 ? json(eta) : json(nullptr)},
                     {"iteration", s.iteration},
                     {"energy", s.energy},
                     {"max_iterations", job.input().options.parameterize.solver.max_iterations},
                     {"charts_done", s.charts_done},
                     {"charts_queued", s.charts_queued},
                     {"faces_done", s.faces_done},
                     {"faces_total", s.faces_total}};
  if (s.status == JobStatus::kQueued) {
    const int pos = queue_position(job);
    doc["queue_position"] = pos < 0 ? json(nullptr) : json(pos);
  } else {
    doc["queue_position"] = nullptr;
  }
  doc["started_at"] = s.status == JobStatus::kQueued || s.started == Clock::time_point{}
                          ? json(nullptr)
                          : json(format_time(s.started));
  doc["finished_at"] = IsFinal(s.status) ? json(format_time(s.finished)) : json(nullptr);
  doc["error"] = s.error ? s.error->ToJson(self) : json(nullptr);
  doc["stats"] = s.status == JobStatus::kSucceeded ? s.stats : json(nullptr);
  doc["memory"] = {
      {"estimate_bytes", job.input().memory_estimate_bytes},
      {"peak_bytes", s.memory_peak_bytes < 0 ? json(nullptr) : json(s.memory_peak_bytes)},
      {"decode_peak_bytes", job.input().decode_peak_bytes < 0 ? json(nullptr)
                                                              : json(job.input().decode_peak_bytes)}};
  if (s.result)
    doc["result"] = {{"format", s.result->format},
                     {"content_type", s.result->content_type},
                     {"bytes", s.result->bytes.size()}};
  extend_job_json(job, s, &doc);
  // What GET .../result?format= can give (both services: the Redis one sets result above).
  if (doc.contains("result") && doc["result"].is_object()) {
    doc["result"]["formats"] = result_formats(job.input().mesh.format);
  }
  return doc;
}

StatusOr<JobService::Result> JobService::result(const Job& job, const JobState& s,
                                               const std::string& requested) const {
  StatusOr<std::string> format = result_format(job.input().mesh, requested);
  if (!format.ok()) return format.status();
  Result out;
  out.asset = s.result;
  if (!out.asset || out.asset->format != *format) {
    if (!s.solved) return IoError("the job's result is not held");
    StatusOr<EncodedAsset> encoded = encode_result(job.input().mesh, *s.solved, *format);
    if (!encoded.ok()) return encoded.status();
    out.asset = std::make_shared<const EncodedAsset>(std::move(encoded).value());
  }
  if (s.solved && s.solved->asset) out.parameterized_primitives = s.solved->parameterized_primitives;
  return out;
}

long LocalJobService::queue_length() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<long>(queue_.size());
}

long LocalJobService::busy_workers() const {
  std::lock_guard<std::mutex> lock(mu_);
  return busy_;
}

std::map<std::string, long> LocalJobService::count_by_status() const {
  std::vector<std::shared_ptr<Job>> all;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [seq, job] : jobs_) all.push_back(job);
  }
  std::map<std::string, long> counts;
  for (JobStatus s : {JobStatus::kQueued, JobStatus::kRunning, JobStatus::kSucceeded,
                      JobStatus::kFailed, JobStatus::kCanceled}) {
    counts[JobStatusName(s)] = 0;
  }
  for (const auto& job : all) ++counts[JobStatusName(job->brief().status)];
  return counts;
}

void LocalJobService::begin_shutdown() {
  accepting_ = false;
  std::deque<std::shared_ptr<Job>> dropped;
  {
    std::lock_guard<std::mutex> lock(mu_);
    dropped.swap(queue_);
  }
  for (const auto& job : dropped) {
    job->request_cancel(CancelReason::kShutdown);
    finish_job(*job, JobStatus::kCanceled,
               MakeProblem(503, "shutting-down", "Service shutting down",
                           "the server stopped before the job started"),
               "canceled");
  }
}

void LocalJobService::finish_shutdown(std::chrono::milliseconds grace) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (threads_.empty() && !janitor_.joinable()) return;
    idle_cv_.wait_for(lock, grace, [&] { return busy_ == 0; });
    for (const auto& [seq, job] : jobs_) {
      if (!IsFinal(job->state().status)) job->request_cancel(CancelReason::kShutdown);
    }
    stopping_ = true;
  }
  work_cv_.notify_all();
  janitor_cv_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  if (janitor_.joinable()) janitor_.join();
}

void LocalJobService::worker_loop() {
  platform::configure_solver_thread();
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping
      job = queue_.front();
      queue_.pop_front();
      ++busy_;
    }
    try {
      runner_.run(*job);
    } catch (...) {
      // run catches everything itself; this is the last line of defence.
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      --busy_;
    }
    idle_cv_.notify_all();
  }
}

void LocalJobService::finish_job(Job& job, JobStatus status, std::optional<Problem> error,
                            const char* why) {
  double seconds = 0;
  {
    // The kept-jobs and result-bytes caps hold at every moment: room is made for this job
    // before it becomes final, under the lock that listing takes, and the bytes are checked
    // again once its result counts.
    std::lock_guard<std::mutex> lock(mu_);
    evict_locked(Clock::now(), /*reserve=*/1);
    job.update([&](JobState& s) {
      s.status = status;
      s.finished = Clock::now();
      if (s.started == Clock::time_point{}) s.started = s.finished;
      s.error = std::move(error);
      seconds = seconds_between(s.started, s.finished);
      if (status == JobStatus::kSucceeded) s.fraction = 1;
    });
    evict_locked(Clock::now());
  }
  // A job stopped by a shutdown keeps its queued record on disk: it runs again after a restart.
  if (!(status == JobStatus::kCanceled && job.cancel_reason() == CancelReason::kShutdown)) {
    persist_final(job);
  }
  const JobState s = job.state();
  metrics_->observe_job(JobStatusName(status), seconds,
                        static_cast<long>(job.input().mesh.faces));
  if (s.memory_peak_bytes >= 0) {
    metrics_->observe_job_memory(s.memory_peak_bytes, job.input().memory_estimate_bytes);
  }

  nlohmann::json fields = {
      {"job", job.id()}, {"status", JobStatusName(status)}, {"seconds", seconds}, {"reason", why}};
  if (s.error) fields["error"] = s.error->detail;
  log_line(status == JobStatus::kFailed ? "warn" : "info", "job finished", fields);
}

}  // namespace unfold::service
