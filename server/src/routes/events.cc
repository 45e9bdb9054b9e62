// A job's progress as server-sent events: GET /v1/jobs/{id}/events.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "routes/respond.h"
#include "routes/routes.h"

namespace unfold::service {
namespace {

constexpr std::uint64_t kNothingSent = ~std::uint64_t{0};

// One step of the stream: the next change as a `job` event, or a keep-alive comment when
// nothing changed for 15 s. False ends the stream (the client left).
bool next_event(const JobService& service, const Job& job, bool stopping, std::uint64_t* seen,
                httplib::DataSink& sink) {
  const JobState s = *seen == kNothingSent
                         ? job.state()
                         : service.wait_change(job, *seen, std::chrono::seconds(15));
  if (s.version == *seen && !IsFinal(s.status)) {
    const std::string ping = ": keep-alive\n\n";
    if (!sink.write(ping.data(), ping.size())) return false;
    if (stopping) sink.done();
    return true;
  }
  *seen = s.version;
  const std::string event = "event: job\nid: " + std::to_string(s.version) +
                            "\ndata: " + dump(service.job_json(job, s)) + "\n\n";
  if (!sink.write(event.data(), event.size())) return false;
  if (IsFinal(s.status)) {
    sink.done();
  } else {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

// Server-sent events: one `job` event per change (at most ~10 a second), a comment every
// 15 s as keep-alive, the stream ends after the final state.
void job_events(const ApiContext& api, const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(api.jobs, req, res, id);
  if (!job) return;
  res.status = 200;
  res.set_header("Cache-Control", "no-cache");
  auto seen = std::make_shared<std::uint64_t>(kNothingSent);
  const JobService* service = &api.jobs;
  const std::atomic<bool>* stop = &api.draining;
  res.set_chunked_content_provider(
      "text/event-stream", [job, seen, service, stop](std::size_t, httplib::DataSink& sink) {
        try {
          return next_event(*service, *job, *stop, seen.get(), sink);
        } catch (const std::exception&) {
          return false;  // the store went away (Redis down): the stream ends, the client retries
        }
      });
}

}  // namespace

std::vector<RouteSpec> event_routes() { return {{"GET", "/v1/jobs/{id}/events", job_events}}; }

}  // namespace unfold::service
