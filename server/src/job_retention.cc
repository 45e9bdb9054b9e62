// Which jobs the service keeps: finished ones go after the TTL or beyond the count and
// result-bytes caps (in memory and in the --data-dir store); the store's jobs are loaded at
// start and a job's final state is written to it.
#include <exception>

#include "job_store.h"
#include "jobs.h"
#include "log.h"
#include "unfold/json/bounded_json.h"
#include "unfold/json/options_json.h"

namespace unfold::service {

void LocalJobService::janitor_loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    janitor_cv_.wait_for(lock, std::chrono::seconds(1));
    evict_locked(Clock::now());
  }
}

// Finished jobs older than the TTL go, then the oldest finished ones beyond max_jobs_kept or
// beyond max_results_mb of result bytes in all.
void LocalJobService::evict_locked(Clock::time_point now, std::size_t reserve) {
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

// The jobs of the --data-dir store, before any worker runs: finished ones as they were (their
// results in the stored default format; other formats converted from the stored UVs or asset),
// queued and running ones queued again in creation order. A job whose input no longer decodes
// fails with that reason.
void LocalJobService::restore() {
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

void LocalJobService::restore_one(StoredJob& sj, int* requeued, int* finished) {
  {
    JobInput input;
    input.idempotency_key = sj.idempotency_key;
    input.payload_hash = sj.payload_hash;
    std::optional<Problem> problem = rebuild_input(sj.upload, sj.options_text, &input);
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

std::optional<Problem> rebuild_input(const MeshUpload& upload, const std::string& options_text,
                                     JobInput* input) {
  input->options_text = options_text;
  input->upload_bytes = upload.bytes.size();
  std::optional<Problem> problem;
  Status st = check_json_depth(options_text, kMaxOptionsDepth, "options");
  const nlohmann::json doc =
      !st.ok() ? nlohmann::json()
               : nlohmann::json::parse(options_text.empty() ? std::string("{}") : options_text,
                                       nullptr, false);
  if (st.ok()) {
    st = doc.is_discarded() ? InvalidArgument("options: invalid JSON")
                            : parse_solve_options(doc, &input->options);
  }
  if (!st.ok()) problem = OptionsProblem(st);
  StatusOr<DecodedMesh> decoded = decode_request_mesh(upload);
  if (!decoded.ok()) {
    if (!problem) problem = StatusProblem(decoded.status());
    input->mesh.format = "unknown";
  } else {
    input->mesh = std::move(decoded).value();
  }
  return problem;
}

void LocalJobService::persist_final(const Job& job) {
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

}  // namespace unfold::service
