#include "job.h"

namespace unfold::service {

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

}  // namespace unfold::service
