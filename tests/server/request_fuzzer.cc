// Fuzz target for the service's request path with no socket: the bytes of one client
// connection go through GuardedServer::serve_bytes, i.e. httplib's request-line and header
// parsing, multipart parsing, the router and its authorisation, the upload checks, format
// sniffing, options parsing (JSON depth), the cheap cost pass, the bounded decode and the
// submission. Jobs that get through run on one small worker (tiny face limit, 1 s timeout).
//
// With clang and -DUNFOLD_BUILD_FUZZERS=ON this is a libFuzzer binary (scripts/fuzz.sh runs it
// for a fixed time under ASan/UBSan); otherwise main() replays the files given on the command
// line (the seeds in tests/server/fuzz_seeds, in every build, sanitizers included).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include "http_api.h"
#include "job_store.h"
#include "jobs.h"
#include "log.h"
#include "mesh_codec.h"
#include "service_metrics.h"

namespace {

struct Service {
  unfold::service::ServerConfig config;
  unfold::service::ServiceMetrics metrics;
  std::unique_ptr<unfold::service::LocalJobService> jobs;
  std::unique_ptr<unfold::service::HttpApi> api;
  Service() {
    unfold::service::set_logging(false);
    config.workers = 1;
    config.queue = 2;
    config.max_faces = 2000;
    config.max_upload_mb = 1;
    config.job_timeout_s = 1;
    config.max_jobs_kept = 8;
    config.max_job_memory_mb = 512;
    config.token = "fuzz-token";  // requests must find the authorised routes too
    jobs = std::make_unique<unfold::service::LocalJobService>(config, &metrics);
    api = std::make_unique<unfold::service::HttpApi>(config, jobs.get(), &metrics);
  }
};

// One server for the whole run, as in production. libFuzzer ends the process from inside its
// loop: an atexit handler stops it there; the replayer stops it (workers joined) before main
// returns, so that no worker still runs while the statics it uses are destroyed.
Service*& service_instance() {
  static Service* service = nullptr;
  return service;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  Service*& service = service_instance();
  if (service == nullptr) {
    service = new Service();
#ifdef UNFOLD_LIBFUZZER
    // libFuzzer ends the process with exit() from inside its loop: stop the worker (joined)
    // before the statics a running job uses are destroyed. The tables it reads are built first,
    // so that they are destroyed after this handler runs (and they are never destroyed anyway).
    (void)unfold::service::known_formats();
    (void)unfold::service::result_formats("obj");
    std::atexit([] {
      delete service_instance();
      service_instance() = nullptr;
    });
#endif
  }
  const std::string request(reinterpret_cast<const char*>(data), size);
  const std::string response = service->api->serve_bytes(request);
  // Every answer is an HTTP response; never a 5xx other than 503 (queue) / 504 (job timeout).
  if (!response.empty() && response.rfind("HTTP/1.1 ", 0) != 0) __builtin_trap();
  for (std::size_t at = response.find("HTTP/1.1 5"); at != std::string::npos;
       at = response.find("HTTP/1.1 5", at + 1)) {
    const std::string code = response.substr(at + 9, 3);
    if (code != "503" && code != "504") __builtin_trap();
  }
  return 0;
}

#ifndef UNFOLD_LIBFUZZER
#include "../fuzz_replay.h"

// request_fuzz_replay [-rss_limit_mb=N] [-timeout=S] PATH...: every file whole and cut at three
// lengths.
int main(int argc, char** argv) {
  const int rc = unfold::fuzz::replay_main(argc, argv, "request_fuzzer", unfold::fuzz::whole_and_cuts);
  delete service_instance();
  service_instance() = nullptr;
  return rc;
}
#endif
