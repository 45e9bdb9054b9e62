// Service configuration: flags override environment variables (UNFOLD_PORT, ...), which
// override the defaults below. Printed at start as one JSON line (the token redacted).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "unfold/status.h"

namespace unfold::service {

// What one client connection may cost (http_server.h enforces it). Flags in parentheses.
struct ConnectionLimits {
  int threads = 64;            // request threads (--http-threads)
  int max_connections = 1024;  // open in all; more get 503 (--max-connections)
  // Per client address; more get 429 (--max-connections-per-client). Generous: behind a
  // reverse proxy or a NAT every client shares one address, and a waiting connection holds no
  // thread, only a descriptor.
  int max_connections_per_client = 256;
  double header_timeout_s = 10;          // first byte to blank line, else 408 (--header-timeout-s)
  double keep_alive_s = 5;               // idle kept-alive connections closed (--keep-alive-s)
  std::size_t max_header_bytes = 16384;  // request line + headers, else 431 (--max-header-kib)
  int max_header_lines = 100;            // header fields, else 431 (--max-header-lines)
  double body_grace_s = 10;              // then the upload must average min_upload_kib_s
                                         // (--body-grace-s)
  double min_upload_kib_s = 4;           // (--min-upload-kib-s)
  double io_timeout_s = 30;              // no progress on a read or write: closed (--io-timeout-s)
  int max_requests_per_connection = 1000;
  nlohmann::json ToJson() const;
};

struct ServerConfig {
  std::string bind = "127.0.0.1";  // --bind / UNFOLD_BIND
  int port = 8080;                 // --port / UNFOLD_PORT (0 = any free port)
  int workers = 0;                 // --workers / UNFOLD_WORKERS (0 = number of cores)
  int queue = 64;                  // --queue / UNFOLD_QUEUE: queued jobs beyond the running ones
  double max_upload_mb = 64;       // --max-upload-mb / UNFOLD_MAX_UPLOAD_MB: request body limit
  int max_faces = 2000000;         // --max-faces / UNFOLD_MAX_FACES: per-job face limit
  double job_timeout_s = 300;      // --job-timeout-s / UNFOLD_JOB_TIMEOUT_S: solve time (0 = none)
  double result_ttl_s = 3600;      // --result-ttl-s / UNFOLD_RESULT_TTL_S: finished jobs kept
  int max_jobs_kept = 1000;      // --max-jobs-kept / UNFOLD_MAX_JOBS_KEPT: oldest finished evicted
  double max_results_mb = 1024;  // --max-results-mb / UNFOLD_MAX_RESULTS_MB: results kept, in all
  double shutdown_grace_s = 10;  // --shutdown-grace-s / UNFOLD_SHUTDOWN_GRACE_S
  // Whether solves run side by side on the workers (see unfold/platform/blas_threads.h): -1 = auto
  // (yes when the loaded BLAS is thread-safe, else one solve at a time), 0 = one at a time, 1 =
  // always.
  int concurrent_solves = -1;  // --concurrent-solves / UNFOLD_CONCURRENT_SOLVES (auto | 0 | 1)
  std::string
      data_dir;  // --data-dir / UNFOLD_DATA_DIR: jobs and results survive restarts (job_store.h)
  std::string token;                      // --token / UNFOLD_TOKEN: bearer token on /v1/* when set
  std::vector<std::string> cors_origins;  // --cors-origins / UNFOLD_CORS_ORIGINS: comma list or *
  // --max-job-memory-mb / UNFOLD_MAX_JOB_MEMORY_MB: the estimated memory of one job (jobs.h,
  // estimate_job_memory) above which it is refused (413). 0 = half the machine's memory.
  double max_job_memory_mb = 0;
  // --decode-slots / UNFOLD_DECODE_SLOTS: uploads decoded at once on the request threads
  // (0 = the number of workers); the others wait for a slot.
  int decode_slots = 0;
  // The assimp formats' decoder child (unfold/scene/decode_sandbox.h, docs/formats.md):
  std::string decoder;              // --decoder / UNFOLD_DECODER: its path ("" = unfold-decode
                                    // beside unfold-server)
  double decoder_timeout_s = 60;    // --decoder-timeout-s: wall clock per upload, then killed
  double decoder_memory_mb = 2048;  // --decoder-memory-mb: its address-space limit (RLIMIT_AS);
                                    // never above max_job_memory_bytes()
  ConnectionLimits connections;

  // Replicas on Redis Streams (redis_jobs.h, docs/deployment.md "Replicas on Redis"). An empty
  // URL keeps everything in this process (the default).
  std::string redis_url;  // --redis / UNFOLD_REDIS_URL: redis://[:password@]host:port[/db]
  std::string redis_prefix = "unfold";  // --redis-prefix / UNFOLD_REDIS_PREFIX: key names' prefix
  std::string role = "all";  // --role / UNFOLD_ROLE: all | api (HTTP, enqueues) | worker (solves)
  double claim_timeout_s = 30;  // --claim-timeout-s: a job idle this long is taken over
  int max_attempts = 3;         // --max-attempts: runs before a job fails as worker-lost
  std::string replica_name;     // --replica-name: consumer names' prefix ("" = host-pid)

  // Resolved job memory budget in bytes.
  std::size_t max_job_memory_bytes() const;
  int decode_slot_count() const;

  std::size_t max_upload_bytes() const {
    return static_cast<std::size_t>(max_upload_mb * 1024.0 * 1024.0);
  }
  // Resolved worker count (workers, or the number of cores when 0).
  int worker_count() const;
  // The configuration as printed at start (token shown as "set" / "").
  nlohmann::json ToJson() const;
};

// Parses environment then argv into *config. kInvalidArgument names the flag or variable.
// Sets *help when --help was given (the caller prints usage()).
Status parse_config(int argc, char** argv, ServerConfig* config, bool* help);
// The URL with its password hidden, for logs.
std::string redacted_redis_url(const std::string& url);
std::string usage();

}  // namespace unfold::service
