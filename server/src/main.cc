// unfold-server: the Unfold HTTP service (API v1). See docs/http-api.md and docs/deployment.md.
//
// Threads: httplib's connection pool answers requests; a fixed pool of solver workers
// (JobService) runs jobs from a bounded queue; this main thread waits for SIGTERM / SIGINT
// (blocked everywhere else) and then drains: readiness off, new jobs 503, queued jobs canceled,
// running jobs given --shutdown-grace-s to finish, then canceled; exit 0.
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <thread>

#include "config.h"
#include "http_api.h"
#include "job_store.h"
#include "jobs.h"
#include "log.h"
#include "mesh_codec.h"
#include "redis_jobs.h"
#include "service_metrics.h"
#include "unfold/platform/allocator.h"
#include "unfold/platform/blas_threads.h"

namespace {

int run(int argc, char** argv) {
  using namespace unfold::service;
  // Block the stop signals before any thread starts, so every thread inherits the mask and
  // only sigwait() below sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  ServerConfig config;
  bool help = false;
  if (const unfold::Status s = parse_config(argc, argv, &config, &help); !s.ok()) {
    std::fprintf(stderr, "unfold-server: %s\n", s.message().c_str());
    return 2;
  }
  if (help) {
    std::fputs(usage().c_str(), stdout);
    return 0;
  }
  {
    // The assimp formats' decoder child: its memory within one job's budget.
    unfold::scene::DecoderOptions decoder;
    decoder.decoder_path = config.decoder;
    decoder.timeout_seconds = config.decoder_timeout_s;
    decoder.max_cpu_seconds = static_cast<int>(std::ceil(config.decoder_timeout_s));
    decoder.max_address_space =
        std::min(static_cast<std::size_t>(config.decoder_memory_mb * 1024 * 1024),
                 config.max_job_memory_bytes());
    decoder.max_output_bytes = std::min(decoder.max_address_space, std::size_t{1} << 30);
    decoder.limits.max_triangles = 4 * static_cast<std::size_t>(config.max_faces);
    decoder.limits.max_vertices = 12 * static_cast<std::size_t>(config.max_faces);
    unfold::service::configure_decoder(decoder);
  }

  // Before any solver thread exists: malloc keeps the memory one job frees for the next
  // (allocator.h), and the BLAS decides whether solves may run side by side.
  const unfold::platform::AllocatorInfo allocator = unfold::platform::configure_allocator();
  const unfold::platform::BlasInfo blas = unfold::platform::configure_blas();
  if (config.concurrent_solves < 0) config.concurrent_solves = blas.thread_safe ? 1 : 0;
  if (config.concurrent_solves == 1 && !blas.thread_safe) {
    log_line("warn", "concurrent solves on a BLAS that is not thread-safe",
             {{"blas", blas.ToJson()}});
  }

  std::unique_ptr<JobStore> store;
  if (!config.data_dir.empty()) {
    unfold::StatusOr<std::unique_ptr<JobStore>> opened = JobStore::Open(config.data_dir);
    if (!opened.ok()) {
      std::fprintf(stderr, "unfold-server: %s\n", opened.status().message().c_str());
      return 2;
    }
    store = std::move(opened).value();
  }

  ServiceMetrics metrics;
  std::unique_ptr<JobService> service;
  if (config.redis_url.empty()) {
    service = std::make_unique<LocalJobService>(config, &metrics, std::move(store));
  } else {
    unfold::StatusOr<std::unique_ptr<RedisJobService>> redis =
        RedisJobService::Open(config, &metrics);
    if (!redis.ok()) {
      std::fprintf(stderr, "unfold-server: --redis: %s\n", redis.status().message().c_str());
      return 2;
    }
    service = std::move(redis).value();
  }
  JobService& jobs = *service;
  HttpApi api(config, &jobs, &metrics);
  int port = 0;
  if (!api.bind(&port)) {
    log_line("error", "cannot listen", {{"bind", config.bind}, {"port", config.port}});
    return 1;
  }
  nlohmann::json fields = {{"version", UNFOLD_VERSION},
                           {"address", config.bind},
                           {"port", port},
                           {"config", config.ToJson()},
                           {"solver_pool",
                            {{"workers", jobs.workers()},
                             {"concurrent_solves", config.concurrent_solves == 1},
                             {"blas", blas.ToJson()},
                             {"allocator", allocator.ToJson()}}}};
  log_line("info", "listening", fields);

  std::thread http([&api] { api.serve(); });

  int signo = 0;
  sigwait(&stop_signals, &signo);
  log_line("info", "shutting down",
           {{"signal", signo == SIGTERM ? "SIGTERM" : "SIGINT"},
            {"grace_s", config.shutdown_grace_s},
            {"running", jobs.busy_workers()},
            {"queued", jobs.queue_length()}});
  api.drain();
  jobs.begin_shutdown();
  jobs.finish_shutdown(
      std::chrono::milliseconds(static_cast<long>(config.shutdown_grace_s * 1000)));
  api.stop();
  http.join();
  log_line("info", "stopped");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unfold-server: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "unfold-server: internal error\n");
  }
  return 1;
}
