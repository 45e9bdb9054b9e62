#include "jobs.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include <sys/random.h>

#include "unfold/platform/blas_threads.h"
#include "alloc_counter.h"
#include "job_store.h"
#include "log.h"
#include "unfold/json/bounded_json.h"
#include "unfold/json/options_json.h"

namespace unfold::service {
namespace {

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

// Rough position of a stage in a job's run, for the progress fraction.
double stage_fraction(Stage stage) {
  switch (stage) {
    case Stage::kValidating:
      return 0.02;
    case Stage::kStructure:
      return 0.05;
    case Stage::kInitializing:
      return 0.1;
    case Stage::kSolving:
      return 0.15;
    case Stage::kMetrics:
      return 0.88;
    case Stage::kCharting:
      return 0.05;
    case Stage::kPacking:
      return 0.9;
    case Stage::kBaking:
      return 0.93;
    case Stage::kEncoding:
      return 0.95;
  }
  return 0;
}

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

const char* JobStatusName(JobStatus status) {
  switch (status) {
    case JobStatus::kQueued:
      return "queued";
    case JobStatus::kRunning:
      return "running";
    case JobStatus::kSucceeded:
      return "succeeded";
    case JobStatus::kFailed:
      return "failed";
    case JobStatus::kCanceled:
      return "canceled";
  }
  return "unknown";
}

bool IsFinal(JobStatus status) {
  return status == JobStatus::kSucceeded || status == JobStatus::kFailed ||
         status == JobStatus::kCanceled;
}

std::optional<JobStatus> JobStatusFromName(const std::string& name) {
  for (JobStatus s : {JobStatus::kQueued, JobStatus::kRunning, JobStatus::kSucceeded,
                      JobStatus::kFailed, JobStatus::kCanceled}) {
    if (name == JobStatusName(s)) return s;
  }
  return std::nullopt;
}

Job::Job(std::string id, JobInput input) : id_(std::move(id)), input_(std::move(input)) {
  state_.created = Clock::now();
}

JobState Job::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return state_;
}

Job::Brief Job::brief() const {
  std::lock_guard<std::mutex> lock(mu_);
  Brief b;
  b.status = state_.status;
  b.finished = state_.finished;
  b.result_bytes = (state_.result ? state_.result->bytes.size() : 0) +
                   (state_.solved ? state_.solved->encoded_bytes() : 0);
  return b;
}

JobState Job::wait_change(std::uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait_for(lock, timeout, [&] { return state_.version != seen || IsFinal(state_.status); });
  return state_;
}

bool Job::request_cancel(CancelReason reason) {
  int expected = static_cast<int>(CancelReason::kNone);
  return cancel_.compare_exchange_strong(expected, static_cast<int>(reason));
}

JobService::JobService(const ServerConfig& config, ServiceMetrics* metrics,
                       std::unique_ptr<JobStore> store)
    : config_(config), metrics_(metrics), store_(std::move(store)) {
  if (store_) restore();
  const int n = config_.worker_count();
  threads_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { worker_loop(); });
  janitor_ = std::thread([this] { janitor_loop(); });
}

JobService::~JobService() {
  begin_shutdown();
  finish_shutdown(std::chrono::milliseconds(0));
}

// The jobs of the --data-dir store, before any worker runs: finished ones as they were (their
// results in the stored default format; other formats converted from the stored UVs or asset),
// queued and running ones queued again in creation order. A job whose input no longer decodes
// fails with that reason.
void JobService::restore() {
  std::vector<std::string> skipped;
  std::vector<StoredJob> stored = store_->load(&skipped);
  for (const std::string& why : skipped) log_line("warn", "data-dir: job skipped", {{"why", why}});
  int requeued = 0, finished = 0;
  for (StoredJob& sj : stored) {
    try {
      restore_one(sj, &requeued, &finished);
    } catch (const std::exception& e) {
      log_line("warn", "data-dir: job skipped", {{"job", sj.id}, {"why", e.what()}});
    }
  }
  log_line("info", "data-dir: jobs restored",
           {{"dir", config_.data_dir}, {"finished", finished}, {"queued_again", requeued},
            {"skipped", skipped.size()}});
}

void JobService::restore_one(StoredJob& sj, int* requeued, int* finished) {
  {
    JobInput input;
    input.options_text = sj.options_text;
    input.idempotency_key = sj.idempotency_key;
    input.payload_hash = sj.payload_hash;
    input.upload_bytes = sj.upload.bytes.size();
    std::optional<Problem> problem;
    Status st = check_json_depth(sj.options_text, kMaxOptionsDepth, "options");
    const nlohmann::json doc =
        !st.ok() ? nlohmann::json()
                 : nlohmann::json::parse(sj.options_text.empty() ? std::string("{}")
                                                                 : sj.options_text,
                                         nullptr, false);
    if (st.ok()) {
      st = doc.is_discarded() ? InvalidArgument("options: invalid JSON")
                              : parse_solve_options(doc, &input.options);
    }
    if (!st.ok()) problem = OptionsProblem(st);
    StatusOr<DecodedMesh> decoded = decode_request_mesh(sj.upload);
    if (!decoded.ok()) {
      if (!problem) problem = StatusProblem(decoded.status());
      input.mesh.format = "unknown";
    } else {
      input.mesh = std::move(decoded).value();
    }
    auto job = std::make_shared<Job>(sj.id, std::move(input));
    std::shared_ptr<const SolvedMesh> solved;
    if (!problem && sj.status == "succeeded" && sj.result) {
      StatusOr<SolvedMesh> s = solved_from_result(job->input().mesh, *sj.result, sj.stats,
                                                  std::move(sj.uv), std::move(sj.encoded));
      if (s.ok()) {
        solved = std::make_shared<const SolvedMesh>(std::move(s).value());
      } else {
        problem = StatusProblem(s.status());
      }
    }
    const bool final = sj.final || problem.has_value();
    job->update([&](JobState& state) {
      state.created = sj.created;
      state.started = sj.started;
      state.finished = sj.finished;
      if (problem) {
        state.status = JobStatus::kFailed;
        state.error = problem;
        if (state.finished == Clock::time_point{}) state.finished = Clock::now();
      } else if (final) {
        state.status = JobStatusFromName(sj.status).value_or(JobStatus::kFailed);
        state.error = sj.error;
        state.stats = sj.stats;
        if (sj.result) state.result = std::make_shared<const EncodedAsset>(*sj.result);
        state.solved = solved;
        state.fraction = state.status == JobStatus::kSucceeded ? 1 : 0;
      } else {
        state.status = JobStatus::kQueued;
        state.started = {};
      }
    });
    const std::uint64_t seq = next_seq_++;
    jobs_[seq] = job;
    by_id_[job->id()] = seq;
    if (!job->input().idempotency_key.empty()) idempotency_[job->input().idempotency_key] = job->id();
    if (final) {
      ++*finished;
      if (problem) persist_final(*job);
    } else {
      queue_.push_back(job);
      ++*requeued;
    }
  }
}

void JobService::persist_final(const Job& job) {
  if (!persisted(job)) return;
  const JobState s = job.state();
  StoredState stored;
  stored.status = JobStatusName(s.status);
  stored.created = s.created;
  stored.started = s.started;
  stored.finished = s.finished;
  if (s.error) stored.error = &*s.error;
  if (s.status == JobStatus::kSucceeded) {
    stored.stats = &s.stats;
    if (s.result) stored.result = s.result.get();
    if (s.solved && !s.solved->asset && s.solved->encoded.empty()) stored.uv = &s.solved->uv;
    if (s.solved && !s.solved->encoded.empty()) stored.encoded = &s.solved->encoded;
  }
  if (const Status st = store_->save_state(job.id(), stored); !st.ok()) {
    log_line("error", "data-dir: cannot save job", {{"job", job.id()}, {"error", st.message()}});
  }
}

JobService::Submit JobService::submit(JobInput input, std::shared_ptr<Job>* job,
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

JobService::Submit JobService::submit_locked(JobInput input, std::shared_ptr<Job>* job,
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

std::shared_ptr<Job> JobService::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : jobs_.at(it->second);
}

bool JobService::cancel_or_delete(const std::shared_ptr<Job>& job) {
  if (cancel(job, CancelReason::kUser)) return true;
  remove(job->id());
  return false;
}

bool JobService::cancel(const std::shared_ptr<Job>& job, CancelReason reason) {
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

void JobService::remove(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = by_id_.find(id);
  if (it == by_id_.end()) return;
  jobs_.erase(it->second);
  by_id_.erase(it);
  if (store_) store_->remove(id);
}

std::vector<JobService::Listed> JobService::list(std::optional<JobStatus> status,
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

int JobService::queue_position(const Job& job) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (std::size_t i = 0; i < queue_.size(); ++i) {
    if (queue_[i].get() == &job) return static_cast<int>(i);
  }
  return -1;
}

nlohmann::json JobService::job_json(const Job& job) const { return job_json(job, job.state()); }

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
  doc["progress"] = {{"fraction", s.status == JobStatus::kSucceeded ? 1.0 : s.fraction},
                     {"iteration", s.iteration},
                     {"energy", s.energy},
                     {"max_iterations", job.input().options.parameterize.solver.max_iterations}};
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
  return doc;
}

long JobService::queue_length() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<long>(queue_.size());
}

long JobService::busy_workers() const {
  std::lock_guard<std::mutex> lock(mu_);
  return busy_;
}

std::map<std::string, long> JobService::count_by_status() const {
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

void JobService::begin_shutdown() {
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

void JobService::finish_shutdown(std::chrono::milliseconds grace) {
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

void JobService::worker_loop() {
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
      run_job(*job);
    } catch (...) {
      // run_job catches everything itself; this is the last line of defence.
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      --busy_;
    }
    idle_cv_.notify_all();
  }
}

void JobService::janitor_loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    janitor_cv_.wait_for(lock, std::chrono::seconds(1));
    evict_locked(Clock::now());
  }
}

// Finished jobs older than the TTL go, then the oldest finished ones beyond max_jobs_kept or
// beyond max_results_mb of result bytes in all.
void JobService::evict_locked(Clock::time_point now, std::size_t reserve) {
  std::vector<std::pair<std::uint64_t, std::size_t>> finished;  // seq, result bytes; oldest first
  std::size_t result_bytes = 0;
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    const Job::Brief s = it->second->brief();
    if (!IsFinal(s.status)) {
      ++it;
    } else if (seconds_between(s.finished, now) > config_.result_ttl_s) {
      if (store_) store_->remove(it->second->id());
      by_id_.erase(it->second->id());
      it = jobs_.erase(it);
    } else {
      // An atlas's or voxel model's other formats are held encoded beside the default one.
      finished.emplace_back(it->first, s.result_bytes);
      result_bytes += s.result_bytes;
      ++it;
    }
  }
  const std::size_t cap = static_cast<std::size_t>(config_.max_jobs_kept);
  const std::size_t keep = cap > reserve ? cap - reserve : 0;
  const double budget = config_.max_results_mb * 1024.0 * 1024.0;
  std::size_t count = finished.size();
  for (const auto& [seq, bytes] : finished) {
    if (count <= keep && static_cast<double>(result_bytes) <= budget) break;
    auto it = jobs_.find(seq);
    if (store_) store_->remove(it->second->id());
    by_id_.erase(it->second->id());
    jobs_.erase(it);
    --count;
    result_bytes -= bytes;
  }
  for (auto it = idempotency_.begin(); it != idempotency_.end();) {
    it = by_id_.count(it->second) ? std::next(it) : idempotency_.erase(it);
  }
}

void JobService::finish_job(Job& job, JobStatus status, std::optional<Problem> error,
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

// One solve at a time (see ServerConfig::concurrent_solves). A mutex and condition variable
// rather than std::timed_mutex, whose pthread_mutex_clocklock ThreadSanitizer does not see.
class JobService::SolveSlot {
 public:
  explicit SolveSlot(JobService* service) : service_(service) {}
  SolveSlot(const SolveSlot&) = delete;
  SolveSlot& operator=(const SolveSlot&) = delete;
  ~SolveSlot() { release(); }

  // Waits for the slot, or until the job is canceled (then the slot is not held).
  void acquire(const Job& job) {
    std::unique_lock<std::mutex> lock(service_->slot_mu_);
    while (service_->slot_busy_ && job.cancel_reason() == CancelReason::kNone) {
      service_->slot_cv_.wait_for(lock, std::chrono::milliseconds(50));
    }
    if (job.cancel_reason() != CancelReason::kNone) return;
    service_->slot_busy_ = true;
    held_ = true;
  }
  void release() {
    if (!held_) return;
    {
      std::lock_guard<std::mutex> lock(service_->slot_mu_);
      service_->slot_busy_ = false;
    }
    held_ = false;
    service_->slot_cv_.notify_one();
  }

 private:
  JobService* service_;
  bool held_ = false;
};

void JobService::run_job(Job& job) {
  // The job counts as queued until it holds the solve slot (when solves are serialised); a
  // cancel or shutdown meanwhile ends it without solving.
  SolveSlot slot(this);
  if (config_.concurrent_solves != 1) slot.acquire(job);
  if (job.cancel_reason() != CancelReason::kNone) {
    finish_job(job, JobStatus::kCanceled,
               job.cancel_reason() == CancelReason::kShutdown
                   ? MakeProblem(503, "shutting-down", "Service shutting down",
                                 "the server stopped before the job started")
                   : MakeProblem(409, "canceled", "Job canceled", "canceled before it started"),
               "canceled");
    return;
  }
  const MemoryScope memory;
  // Recorded on the job before finish_job publishes its final state.
  struct RecordPeak {
    Job& job;
    const MemoryScope& memory;
    void operator()() const {
      const std::int64_t peak = memory.peak();
      job.update([&](JobState& s) { s.memory_peak_bytes = peak; });
    }
  } record_peak{job, memory};
  const auto started = Clock::now();
  job.update([&](JobState& s) {
    s.status = JobStatus::kRunning;
    s.started = started;
    s.stage = StageName(Stage::kValidating);
  });
  log_line("info", "job started", {{"job", job.id()}});
  const bool has_deadline = config_.job_timeout_s > 0;
  const auto deadline = started + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(config_.job_timeout_s));
  const int max_iterations = std::max(1, job.input().options.parameterize.solver.max_iterations);
  try {
    auto progress = [&](const Progress& p) {
      job.update([&](JobState& s) {
        s.stage = StageName(p.stage);
        // Charting, packing, baking and encoding report items done, not minimiser iterations.
        const bool ticked = p.stage == Stage::kCharting || p.stage == Stage::kPacking ||
                            p.stage == Stage::kBaking || p.stage == Stage::kEncoding;
        if (!ticked) {
          s.iteration = p.iteration;
          s.energy = p.energy;
        }
        double f = stage_fraction(p.stage);
        if (p.stage == Stage::kSolving) {
          f += 0.75 * std::min(1.0, static_cast<double>(p.iteration) / max_iterations);
        }
        s.fraction = std::max(s.fraction, f);
      });
      if (job.cancel_reason() != CancelReason::kNone) return false;
      if (has_deadline && Clock::now() > deadline) {
        job.request_cancel(CancelReason::kTimeout);
        return false;
      }
      return true;
    };
    StatusOr<SolvedMesh> solved =
        solve_mesh(job.input().mesh, job.input().options, progress);
    slot.release();
    const CancelReason reason = job.cancel_reason();
    if (reason == CancelReason::kTimeout) {
      Problem p = MakeProblem(504, "job-timeout", "Job timed out",
                              "the solve took longer than the server's job timeout of " +
                                  std::to_string(config_.job_timeout_s) + " s");
      record_peak();
      finish_job(job, JobStatus::kFailed, p, "timeout");
      return;
    }
    if (reason == CancelReason::kClientGone) {
      record_peak();
      finish_job(job, JobStatus::kCanceled,
                 MakeProblem(499, "client-closed", "Client closed the request",
                             "the synchronous request's client disconnected"),
                 "client_gone");
      return;
    }
    if (reason == CancelReason::kUser || reason == CancelReason::kShutdown) {
      const bool user = reason == CancelReason::kUser;
      record_peak();
      finish_job(job, JobStatus::kCanceled,
          user ? MakeProblem(409, "canceled", "Job canceled", "canceled by DELETE while running")
               : MakeProblem(503, "shutting-down", "Service shutting down",
                             "the server stopped while the job was running"),
          "canceled");
      return;
    }
    if (!solved.ok()) {
      record_peak();
      finish_job(job, JobStatus::kFailed, StatusProblem(solved.status()),
                 StatusCodeName(solved.status().code()));
      return;
    }
    job.update([&](JobState& s) {
      s.stage = "encoding";
      s.fraction = std::max(s.fraction, 0.96);
    });
    auto result = std::make_shared<const SolvedMesh>(std::move(solved).value());
    StatusOr<std::string> format = result_format(job.input().mesh, "");
    StatusOr<EncodedAsset> encoded = format.ok()
                                         ? encode_result(job.input().mesh, *result, *format)
                                         : StatusOr<EncodedAsset>(format.status());
    if (!encoded.ok()) {
      Problem p = StatusProblem(encoded.status());
      p.status = 500;
      record_peak();
      finish_job(job, JobStatus::kFailed, p, "encode_failed");
      return;
    }
    auto asset = std::make_shared<const EncodedAsset>(std::move(encoded).value());
    job.update([&](JobState& s) {
      s.stats = result->stats;
      s.result = asset;
      s.solved = result;
    });
    record_peak();
    finish_job(job, JobStatus::kSucceeded, std::nullopt, "ok");
  } catch (const std::exception& e) {
    record_peak();
    finish_job(job, JobStatus::kFailed,
        MakeProblem(500, "internal", "Internal error", std::string("internal error: ") + e.what()),
        "exception");
  } catch (...) {
    record_peak();
    finish_job(job, JobStatus::kFailed,
               MakeProblem(500, "internal", "Internal error", "internal error (unknown exception)"),
               "exception");
  }
}

}  // namespace unfold::service
