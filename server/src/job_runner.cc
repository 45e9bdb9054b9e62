#include "job_runner.h"

#include <algorithm>
#include <exception>

#include "alloc_counter.h"
#include "log.h"
#include "mesh_codec.h"

namespace unfold::service {
namespace {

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

}  // namespace

// One solve at a time (see ServerConfig::concurrent_solves). A mutex and condition variable
// rather than std::timed_mutex, whose pthread_mutex_clocklock ThreadSanitizer does not see.
class JobRunner::SolveSlot {
 public:
  explicit SolveSlot(JobRunner* service) : service_(service) {}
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
  JobRunner* service_;
  bool held_ = false;
};

void JobRunner::run(Job& job) {
  // The job counts as queued until it holds the solve slot (when solves are serialised); a
  // cancel or shutdown meanwhile ends it without solving.
  SolveSlot slot(this);
  if (config_.concurrent_solves != 1) slot.acquire(job);
  if (job.cancel_reason() != CancelReason::kNone) {
    finish_(job, JobStatus::kCanceled,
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
        const double faces = progress_fraction(p);
        if (faces >= 0) {
          // An atlas: its charts' faces laid out, from charting (0.05) to the metrics (0.88);
          // a chart's iterations say nothing of the job.
          f = stage_fraction(Stage::kCharting) +
              (stage_fraction(Stage::kMetrics) - stage_fraction(Stage::kCharting)) * faces;
          s.charts_done = p.charts_done;
          s.charts_queued = p.charts_queued;
          s.faces_done = p.faces_done;
          s.faces_total = p.faces_total;
        } else if (p.stage == Stage::kSolving) {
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
      finish_(job, JobStatus::kFailed, p, "timeout");
      return;
    }
    if (reason == CancelReason::kClientGone) {
      record_peak();
      finish_(job, JobStatus::kCanceled,
                 MakeProblem(499, "client-closed", "Client closed the request",
                             "the synchronous request's client disconnected"),
                 "client_gone");
      return;
    }
    if (reason == CancelReason::kUser || reason == CancelReason::kShutdown ||
        reason == CancelReason::kSuperseded) {
      const bool user = reason == CancelReason::kUser;
      record_peak();
      finish_(job, JobStatus::kCanceled,
          user ? MakeProblem(409, "canceled", "Job canceled", "canceled by DELETE while running")
               : MakeProblem(503, "shutting-down", "Service shutting down",
                             "the server stopped while the job was running"),
          "canceled");
      return;
    }
    if (!solved.ok()) {
      record_peak();
      finish_(job, JobStatus::kFailed, StatusProblem(solved.status()),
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
      finish_(job, JobStatus::kFailed, p, "encode_failed");
      return;
    }
    auto asset = std::make_shared<const EncodedAsset>(std::move(encoded).value());
    job.update([&](JobState& s) {
      s.stats = result->stats;
      s.result = asset;
      s.solved = result;
    });
    record_peak();
    finish_(job, JobStatus::kSucceeded, std::nullopt, "ok");
  } catch (const std::exception& e) {
    record_peak();
    finish_(job, JobStatus::kFailed,
        MakeProblem(500, "internal", "Internal error", std::string("internal error: ") + e.what()),
        "exception");
  } catch (...) {
    record_peak();
    finish_(job, JobStatus::kFailed,
               MakeProblem(500, "internal", "Internal error", "internal error (unknown exception)"),
               "exception");
  }
}

}  // namespace unfold::service
