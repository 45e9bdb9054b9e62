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

// Server-sent events: one `job` event per change (at most ~10 a second), a comment every
// 15 s as keep-alive, the stream ends after the final state.
void job_events(const ApiContext& api, const Request& req, Response& res, const std::string& id) {
  auto job = find_or_404(api.jobs, req, res, id);
  if (!job) return;
  res.status = 200;
  res.set_header("Cache-Control", "no-cache");
  auto seen = std::make_shared<std::uint64_t>(~std::uint64_t{0});
  JobService* service = &api.jobs;
  const std::atomic<bool>* stop = &api.draining;
  res.set_chunked_content_provider(
      "text/event-stream", [job, seen, service, stop](std::size_t, httplib::DataSink& sink) {
        JobState s = *seen == ~std::uint64_t{0} ? job->state()
                                                : job->wait_change(*seen, std::chrono::seconds(15));
        if (s.version == *seen && !IsFinal(s.status)) {
          const std::string ping = ": keep-alive\n\n";
          if (!sink.write(ping.data(), ping.size())) return false;
          if (*stop) sink.done();
          return true;
        }
        *seen = s.version;
        const std::string event = "event: job\nid: " + std::to_string(s.version) +
                                  "\ndata: " + dump(service->job_json(*job, s)) + "\n\n";
        if (!sink.write(event.data(), event.size())) return false;
        if (IsFinal(s.status)) {
          sink.done();
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        return true;
      });
}

}  // namespace

std::vector<RouteSpec> event_routes() { return {{"GET", "/v1/jobs/{id}/events", job_events}}; }

}  // namespace unfold::service
