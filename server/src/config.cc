#include "config.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <thread>

namespace unfold::service {
namespace {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (char c : text + ",") {
    if (c == ',') {
      while (!item.empty() && item.back() == ' ') item.pop_back();
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else if (!(c == ' ' && item.empty())) {
      item += c;
    }
  }
  return out;
}

Status parse_int(const std::string& name, const std::string& text, int lo, int hi, int* out) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || v < lo || v > hi) {
    return InvalidArgument(name + ": expected an integer in [" + std::to_string(lo) + ", " +
                           std::to_string(hi) + "], got '" + text + "'");
  }
  *out = static_cast<int>(v);
  return Status::Ok();
}

Status parse_number(const std::string& name, const std::string& text, double lo, double* out) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0 || !std::isfinite(v) || v < lo) {
    return InvalidArgument(name + ": expected a number >= " + std::to_string(lo) + ", got '" +
                           text + "'");
  }
  *out = v;
  return Status::Ok();
}

using Setter = std::function<Status(const std::string& name, const std::string& value)>;

std::map<std::string, Setter> setters(ServerConfig* c) {
  return {
      {"bind",
       [c](const std::string&, const std::string& v) {
         c->bind = v;
         return v.empty() ? InvalidArgument("bind: empty address") : Status::Ok();
       }},
      {"port", [c](const std::string& n,
                   const std::string& v) { return parse_int(n, v, 0, 65535, &c->port); }},
      {"workers", [c](const std::string& n,
                      const std::string& v) { return parse_int(n, v, 0, 1024, &c->workers); }},
      {"queue", [c](const std::string& n,
                    const std::string& v) { return parse_int(n, v, 0, 1000000, &c->queue); }},
      {"max-upload-mb",
       [c](const std::string& n, const std::string& v) {
         Status s = parse_number(n, v, 0, &c->max_upload_mb);
         if (s.ok() && c->max_upload_mb <= 0) return InvalidArgument(n + ": must be > 0");
         return s;
       }},
      {"max-faces",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 1, 2000000000, &c->max_faces);
       }},
      {"job-timeout-s",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->job_timeout_s);
       }},
      {"result-ttl-s",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->result_ttl_s);
       }},
      {"max-jobs-kept",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 1, 100000000, &c->max_jobs_kept);
       }},
      {"max-results-mb",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->max_results_mb);
       }},
      {"shutdown-grace-s",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->shutdown_grace_s);
       }},
      {"concurrent-solves",
       [c](const std::string& n, const std::string& v) {
         if (v == "auto") {
           c->concurrent_solves = -1;
           return Status::Ok();
         }
         return parse_int(n, v, 0, 1, &c->concurrent_solves);
       }},
      {"data-dir",
       [c](const std::string& n, const std::string& v) {
         if (v.empty()) return InvalidArgument(n + ": expected a folder");
         c->data_dir = v;
         return Status::Ok();
       }},
      {"token",
       [c](const std::string&, const std::string& v) {
         c->token = v;
         return Status::Ok();
       }},
      {"cors-origins",
       [c](const std::string&, const std::string& v) {
         c->cors_origins = split_list(v);
         return Status::Ok();
       }},
      {"max-job-memory-mb",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->max_job_memory_mb);
       }},
      {"decode-slots",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 0, 1024, &c->decode_slots);
       }},
      {"decoder",
       [c](const std::string& n, const std::string& v) {
         if (v.empty()) return InvalidArgument(n + ": expected the unfold-decode executable");
         c->decoder = v;
         return Status::Ok();
       }},
      {"decoder-timeout-s",
       [c](const std::string& n, const std::string& v) {
         Status s = parse_number(n, v, 0.1, &c->decoder_timeout_s);
         if (s.ok() && c->decoder_timeout_s > 3600) return InvalidArgument(n + ": at most 3600");
         return s;
       }},
      {"decoder-memory-mb",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 64, &c->decoder_memory_mb);
       }},
      {"redis",
       [c](const std::string& n, const std::string& v) {
         if (v.rfind("redis://", 0) != 0) {
           return InvalidArgument(n + ": expected redis://[:password@]host:port[/db], got '" + v +
                                  "'");
         }
         c->redis_url = v;
         return Status::Ok();
       }},
      {"redis-prefix",
       [c](const std::string& n, const std::string& v) {
         const bool ok =
             !v.empty() && v.size() <= 64 && std::all_of(v.begin(), v.end(), [](unsigned char ch) {
               return std::isalnum(ch) || ch == '-' || ch == '_' || ch == '.';
             });
         if (!ok) return InvalidArgument(n + ": expected 1-64 of [A-Za-z0-9._-], got '" + v + "'");
         c->redis_prefix = v;
         return Status::Ok();
       }},
      {"role",
       [c](const std::string& n, const std::string& v) {
         if (v != "all" && v != "api" && v != "worker") {
           return InvalidArgument(n + ": expected all, api or worker, got '" + v + "'");
         }
         c->role = v;
         return Status::Ok();
       }},
      {"claim-timeout-s",
       [c](const std::string& n, const std::string& v) {
         Status s = parse_number(n, v, 0, &c->claim_timeout_s);
         if (s.ok() && c->claim_timeout_s < 0.5) return InvalidArgument(n + ": must be >= 0.5");
         return s;
       }},
      {"max-attempts",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 1, 100, &c->max_attempts);
       }},
      {"replica-name",
       [c](const std::string& n, const std::string& v) {
         const bool ok = !v.empty() && v.size() <= 100 &&
                         std::all_of(v.begin(), v.end(),
                                     [](unsigned char ch) { return std::isgraph(ch) != 0; });
         if (!ok) return InvalidArgument(n + ": expected 1-100 printable characters, no spaces");
         c->replica_name = v;
         return Status::Ok();
       }},
      {"http-threads",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 1, 4096, &c->connections.threads);
       }},
      {"max-connections",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 1, 100000, &c->connections.max_connections);
       }},
      {"max-connections-per-client",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 1, 100000, &c->connections.max_connections_per_client);
       }},
      {"header-timeout-s",
       [c](const std::string& n, const std::string& v) {
         Status s = parse_number(n, v, 0, &c->connections.header_timeout_s);
         if (s.ok() && c->connections.header_timeout_s <= 0)
           return InvalidArgument(n + ": must be > 0");
         return s;
       }},
      {"keep-alive-s",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->connections.keep_alive_s);
       }},
      {"max-header-kib",
       [c](const std::string& n, const std::string& v) {
         int kib = 0;
         Status s = parse_int(n, v, 1, 1024, &kib);
         if (s.ok()) c->connections.max_header_bytes = static_cast<std::size_t>(kib) * 1024;
         return s;
       }},
      {"max-header-lines",
       [c](const std::string& n, const std::string& v) {
         return parse_int(n, v, 1, 10000, &c->connections.max_header_lines);
       }},
      {"body-grace-s",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->connections.body_grace_s);
       }},
      {"min-upload-kib-s",
       [c](const std::string& n, const std::string& v) {
         return parse_number(n, v, 0, &c->connections.min_upload_kib_s);
       }},
      {"io-timeout-s",
       [c](const std::string& n, const std::string& v) {
         Status s = parse_number(n, v, 0, &c->connections.io_timeout_s);
         if (s.ok() && c->connections.io_timeout_s <= 0)
           return InvalidArgument(n + ": must be > 0");
         return s;
       }},
  };
}

// "max-upload-mb" -> "UNFOLD_MAX_UPLOAD_MB"; --redis is UNFOLD_REDIS_URL.
std::string env_name(const std::string& flag) {
  if (flag == "redis") return "UNFOLD_REDIS_URL";
  std::string out = "UNFOLD_";
  for (char ch : flag)
    out += ch == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return out;
}

}  // namespace

nlohmann::json ConnectionLimits::ToJson() const {
  return {{"http_threads", threads},
          {"max_connections", max_connections},
          {"max_connections_per_client", max_connections_per_client},
          {"header_timeout_s", header_timeout_s},
          {"keep_alive_s", keep_alive_s},
          {"max_header_bytes", max_header_bytes},
          {"max_header_lines", max_header_lines},
          {"body_grace_s", body_grace_s},
          {"min_upload_kib_s", min_upload_kib_s},
          {"io_timeout_s", io_timeout_s}};
}

std::size_t ServerConfig::max_job_memory_bytes() const {
  if (max_job_memory_mb > 0) return static_cast<std::size_t>(max_job_memory_mb * 1024.0 * 1024.0);
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return std::size_t{4} << 30;
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) / 2;
}

int ServerConfig::decode_slot_count() const {
  return decode_slots > 0 ? decode_slots : worker_count();
}

int ServerConfig::worker_count() const {
  if (workers > 0) return workers;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

nlohmann::json ServerConfig::ToJson() const {
  return {{"bind", bind},
          {"port", port},
          {"workers", worker_count()},
          {"queue", queue},
          {"max_upload_mb", max_upload_mb},
          {"max_faces", max_faces},
          {"job_timeout_s", job_timeout_s},
          {"result_ttl_s", result_ttl_s},
          {"max_jobs_kept", max_jobs_kept},
          {"max_results_mb", max_results_mb},
          {"shutdown_grace_s", shutdown_grace_s},
          {"concurrent_solves",
           concurrent_solves < 0 ? nlohmann::json("auto") : nlohmann::json(concurrent_solves == 1)},
          {"data_dir", data_dir},
          {"token", token.empty() ? "" : "set"},
          {"cors_origins", cors_origins},
          {"max_job_memory_mb", static_cast<double>(max_job_memory_bytes()) / (1024.0 * 1024.0)},
          {"decode_slots", decode_slot_count()},
          {"decoder",
           {{"path", decoder}, {"timeout_s", decoder_timeout_s}, {"memory_mb", decoder_memory_mb}}},
          {"connections", connections.ToJson()},
          {"redis", redis_url.empty() ? nlohmann::json(nullptr)
                                      : nlohmann::json({{"url", redacted_redis_url(redis_url)},
                                                        {"prefix", redis_prefix},
                                                        {"role", role},
                                                        {"claim_timeout_s", claim_timeout_s},
                                                        {"max_attempts", max_attempts}})}};
}

std::string redacted_redis_url(const std::string& url) {
  const std::size_t at = url.rfind('@');
  return at == std::string::npos ? url : "redis://***" + url.substr(at);
}

std::string usage() {
  return "Usage: unfold-server [--bind ADDR] [--port N] [--workers N] [--queue N]\n"
         "                     [--max-upload-mb MB] [--max-faces N] [--job-timeout-s S]\n"
         "                     [--result-ttl-s S] [--max-jobs-kept N] [--max-results-mb MB]\n"
         "                     [--shutdown-grace-s S]\n"
         "                     [--concurrent-solves auto|0|1] [--token TOKEN] [--cors-origins "
         "LIST]\n"
         "                     [--max-job-memory-mb MB] [--decode-slots N] [connection flags]\n"
         "\n"
         "Serves the UV parameterization over HTTP (API v1, see GET /v1/openapi.json).\n"
         "Every flag can also be set by an environment variable: --max-upload-mb is\n"
         "UNFOLD_MAX_UPLOAD_MB, and so on; flags win.\n"
         "\n"
         "  --bind ADDR            listen address (default 127.0.0.1)\n"
         "  --port N               listen port (default 8080; 0 = any free port)\n"
         "  --workers N            solver threads (default 0 = number of cores)\n"
         "  --queue N              jobs waiting beyond the running ones (default 64)\n"
         "  --max-upload-mb MB     request body limit (default 64)\n"
         "  --max-faces N          faces per job (default 2000000)\n"
         "  --job-timeout-s S      solve time per job, 0 = none (default 300)\n"
         "  --result-ttl-s S       how long finished jobs and results are kept (default 3600)\n"
         "  --max-jobs-kept N      finished jobs kept at most, oldest evicted (default 1000)\n"
         "  --max-results-mb MB    result bytes kept in all, oldest evicted (default 1024)\n"
         "  --shutdown-grace-s S   on SIGTERM, time running jobs get to finish (default 10)\n"
         "  --concurrent-solves auto|0|1  solves side by side on the workers (1), one at a\n"
         "                         time (0), or auto (default): side by side when the loaded\n"
         "                         BLAS is thread-safe (openblas-pthread, reference BLAS; not\n"
         "                         openblas-serial)\n"
         "  --data-dir DIR         keep accepted jobs and finished results in DIR; they\n"
         "                         survive a restart (queued and running jobs run again)\n"
         "  --token TOKEN          require 'Authorization: Bearer TOKEN' on /v1/*\n"
         "  --cors-origins LIST    comma-separated allowed origins, or * (default none)\n"
         "\n"
         "Replicas on Redis Streams (docs/deployment.md, \"Replicas on Redis\"):\n"
         "  --redis URL            redis://[:password@]host:port[/db]: the queue, jobs, inputs,\n"
         "                         results and progress live there, shared by every replica\n"
         "                         (default none: everything in this process)\n"
         "  --redis-prefix P       key names start with P: (default unfold)\n"
         "  --role all|api|worker  api serves HTTP and enqueues, worker solves (and serves\n"
         "                         /healthz, /readyz, /metrics), all does both (default all)\n"
         "  --claim-timeout-s S    a running job whose worker stops refreshing its claim for S\n"
         "                         is taken over by another worker (default 30)\n"
         "  --max-attempts N       runs of a job before it fails as worker-lost (default 3)\n"
         "  --replica-name NAME    this replica's consumer names (default host-pid)\n"
         "\n"
         "Budgets (a job's estimate is checked before it is accepted):\n"
         "  --max-job-memory-mb MB estimated memory one job may take, else 413 (default 0 =\n"
         "                         half the machine's memory)\n"
         "  --decode-slots N       uploads decoded at once (default 0 = --workers)\n"
         "  --decoder PATH         the assimp formats' decoder child (default unfold-decode\n"
         "                         beside unfold-server)\n"
         "  --decoder-timeout-s S  its wall-clock limit per upload (default 60)\n"
         "  --decoder-memory-mb MB its address-space limit (default 2048, at most the job\n"
         "                         memory budget)\n"
         "\n"
         "Connections (slow and hostile clients):\n"
         "  --http-threads N       request threads (default 64); a connection waiting for its\n"
         "                         request headers holds none\n"
         "  --max-connections N    open connections in all, more get 503 (default 1024)\n"
         "  --max-connections-per-client N  per client address, more get 429 (default 256)\n"
         "  --header-timeout-s S   request line + headers must arrive within S, else 408\n"
         "                         (default 10)\n"
         "  --keep-alive-s S       idle kept-alive connections are closed after S (default 5)\n"
         "  --max-header-kib K     request line + headers at most K KiB, else 431 (default 16)\n"
         "  --max-header-lines N   header fields at most N, else 431 (default 100)\n"
         "  --body-grace-s S       after S, an upload must average --min-upload-kib-s, else\n"
         "  --min-upload-kib-s R   the connection is closed (defaults 10 s, 4 KiB/s)\n"
         "  --io-timeout-s S       a read or write that makes no progress for S ends the\n"
         "                         connection (default 30)\n";
}

Status parse_config(int argc, char** argv, ServerConfig* config, bool* help) {
  *help = false;
  auto table = setters(config);
  for (const auto& [flag, set] : table) {
    const std::string var = env_name(flag);
    if (const char* value = std::getenv(var.c_str()); value != nullptr && *value != '\0') {
      if (Status s = set(var, value); !s.ok()) return s;
    }
  }
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      *help = true;
      return Status::Ok();
    }
    if (arg.rfind("--", 0) != 0) return InvalidArgument("unexpected argument '" + arg + "'");
    std::string name = arg.substr(2), value;
    const std::size_t eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.resize(eq);
    } else {
      if (i + 1 >= argc) return InvalidArgument("--" + name + ": needs a value");
      value = argv[++i];
    }
    auto it = table.find(name);
    if (it == table.end()) return InvalidArgument("unknown flag '--" + name + "' (see --help)");
    if (Status s = it->second("--" + name, value); !s.ok()) return s;
  }
  if (!config->redis_url.empty() && !config->data_dir.empty()) {
    return InvalidArgument(
        "--data-dir and --redis exclude each other: with --redis the jobs "
        "live in Redis (run it with AOF for durability)");
  }
  if (config->redis_url.empty() && config->role != "all") {
    return InvalidArgument("--role " + config->role +
                           " needs --redis (replicas share a queue "
                           "there)");
  }
  return Status::Ok();
}

}  // namespace unfold::service
