#include "redis_jobs.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>

#include "job_store.h"
#include "log.h"
#include "unfold/json/bounded_json.h"
#include "unfold/platform/blas_threads.h"

namespace unfold::service {
namespace {

using Json = nlohmann::json;

// The queue: the stream P:jobs and its one consumer group (deploy/ and KEDA name them too;
// tests/server/deploy_lint.py checks that they agree).
constexpr const char* kStream = "jobs";
constexpr const char* kGroup = "workers";

long long now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             Clock::now().time_since_epoch())
      .count();
}
Clock::time_point from_ms(long long ms) {
  return Clock::time_point(
      std::chrono::duration_cast<Clock::duration>(std::chrono::milliseconds(ms)));
}
long long to_ms(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
}

// Doubles as text that reads back to the same value.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

Json parse_field(const RedisReply* r) {
  if (r == nullptr || r->str.empty()) return Json();
  Status depth;
  Json j = parse_json_bounded(r->str, kMaxRecordDepth, &depth);
  return j.is_discarded() ? Json() : j;
}

std::string field_text(const RedisReply& hash, const std::string& name) {
  const RedisReply* r = hash.field(name);
  return r == nullptr ? std::string() : r->str;
}


std::string default_replica_name() {
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unfold");
  return std::string(host) + "-" + std::to_string(getpid());
}

// Every change of a record is one of these scripts: atomic on the Redis side, so that an api
// replica canceling and a worker starting the same job never both win.
//
// The functions the scripts that make a job final (FINISH, CANCEL) and REMOVE share:
// the caps hold at every moment, as in one process (room is made in the same script that adds
// a finished job).
//   drop(id, K): deletes a job's keys and its places in the sets; returns its result bytes.
//   make_room(K, cap, budget, adding): drops the oldest finished jobs until one more of
//   `adding` result bytes fits under --max-jobs-kept and --max-results-mb.
//   make_final(K, record, events, id, finished_ms, fields): the record's final fields, its
//   version and event, and its place among the finished.
//   K = {finished, index, queued, result_bytes, record_prefix, idem_prefix}
const char* kRetention = R"lua(
local function drop(id, K)
  local rk = K.record_prefix .. id
  local bytes = tonumber(redis.call('HGET', rk, 'result_bytes') or '0') or 0
  local idem = redis.call('HGET', rk, 'idem')
  if redis.call('ZREM', K.finished, id) == 1 and bytes > 0 then
    redis.call('DECRBY', K.result_bytes, bytes)
  end
  redis.call('ZREM', K.index, id)
  redis.call('ZREM', K.queued, id)
  if idem and idem ~= '' and redis.call('GET', K.idem_prefix .. idem) == id then
    redis.call('DEL', K.idem_prefix .. idem)
  end
  redis.call('DEL', rk, rk .. ':input', rk .. ':result', rk .. ':events')
  return bytes
end
-- A job becomes final: out of the queue, its record's `fields` set and its version bumped, an
-- event for its readers, and its place among the finished (by finish time).
local function make_final(K, record, events, id, finished_ms, fields)
  redis.call('ZREM', K.queued, id)
  redis.call('HSET', record, unpack(fields))
  local v = redis.call('HINCRBY', record, 'version', 1)
  redis.call('XADD', events, 'MAXLEN', '~', '64', '*', 'v', v)
  redis.call('ZADD', K.finished, finished_ms, id)
end
local function make_room(K, cap, budget, adding)
  local n = redis.call('ZCARD', K.finished)
  local bytes = tonumber(redis.call('GET', K.result_bytes) or '0') or 0
  while n > 0 and (n + 1 > cap or bytes + adding > budget) do
    local oldest = redis.call('ZRANGE', K.finished, 0, 0)[1]
    bytes = bytes - drop(oldest, K)
    n = n - 1
  end
end
)lua";

// SUBMIT  KEYS record queued stream index seq idem input
//         ARGV id limit has_idem idem_ttl_s record_prefix created_ms input_json payload_hash
//              sync idem
const char* kSubmit = R"lua(
if ARGV[3] == '1' then
  local existing = redis.call('GET', KEYS[6])
  if existing and redis.call('EXISTS', ARGV[5] .. existing) == 1 then
    return {'existing', existing}
  end
end
if redis.call('ZCARD', KEYS[2]) >= tonumber(ARGV[2]) then return {'full', ''} end
local seq = redis.call('INCR', KEYS[5])
redis.call('HSET', KEYS[1], 'id', ARGV[1], 'status', 'queued', 'version', '1',
  'created_ms', ARGV[6], 'input', ARGV[7], 'payload_hash', ARGV[8], 'sync', ARGV[9],
  'attempts', '0', 'seq', seq, 'idem', ARGV[10])
redis.call('PERSIST', KEYS[7])
redis.call('ZADD', KEYS[4], seq, ARGV[1])
redis.call('ZADD', KEYS[2], seq, ARGV[1])
redis.call('XADD', KEYS[3], '*', 'job', ARGV[1])
if ARGV[3] == '1' then redis.call('SET', KEYS[6], ARGV[1], 'EX', ARGV[4]) end
return {'ok', tostring(seq)}
)lua";

// START   KEYS record queued events   ARGV id now_ms attempts worker
const char* kStart = R"lua(
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return 'gone' end
if st ~= 'queued' and st ~= 'running' then return st end
redis.call('ZREM', KEYS[2], ARGV[1])
redis.call('HSET', KEYS[1], 'status', 'running', 'started_ms', ARGV[2], 'attempts', ARGV[3],
  'worker', ARGV[4], 'stage', 'validating', 'fraction', '0', 'iteration', '0', 'energy', '0')
local v = redis.call('HINCRBY', KEYS[1], 'version', 1)
redis.call('XADD', KEYS[3], 'MAXLEN', '~', '64', '*', 'v', v)
return 'run'
)lua";

// PROGRESS KEYS record events   ARGV stage iteration energy fraction attempt charts_done
//          charts_queued faces_done faces_total
// -> {status, cancel}: the cancel field ("" = none) for the worker to act on; "stale" when the
// job is another attempt's now.
const char* kProgress = R"lua(
local st = redis.call('HGET', KEYS[1], 'status')
if st ~= 'running' then return {st or 'gone', ''} end
if redis.call('HGET', KEYS[1], 'attempts') ~= ARGV[5] then return {'stale', ''} end
redis.call('HSET', KEYS[1], 'stage', ARGV[1], 'iteration', ARGV[2], 'energy', ARGV[3],
  'fraction', ARGV[4], 'charts_done', ARGV[6], 'charts_queued', ARGV[7], 'faces_done', ARGV[8],
  'faces_total', ARGV[9])
local v = redis.call('HINCRBY', KEYS[1], 'version', 1)
redis.call('XADD', KEYS[2], 'MAXLEN', '~', '64', '*', 'v', v)
return {'running', redis.call('HGET', KEYS[1], 'cancel') or ''}
)lua";

// CANCEL  KEYS record queued events finished index result_bytes
//         ARGV id now_ms error_json reason cap budget record_prefix idem_prefix
// A queued job is canceled here; a running one gets the cancel field its worker polls.
const char* kCancel = R"lua(
local K = {finished = KEYS[4], index = KEYS[5], queued = KEYS[2], result_bytes = KEYS[6],
           record_prefix = ARGV[7], idem_prefix = ARGV[8]}
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return 'gone' end
if st == 'queued' then
  make_room(K, tonumber(ARGV[5]), tonumber(ARGV[6]), 0)
  make_final(K, KEYS[1], KEYS[3], ARGV[1], ARGV[2],
             {'status', 'canceled', 'finished_ms', ARGV[2], 'error', ARGV[3], 'result_bytes', '0'})
  return 'canceled'
end
if st == 'running' then
  redis.call('HSET', KEYS[1], 'cancel', ARGV[4])
  return 'running'
end
return 'final'
)lua";

// FINISH  KEYS record queued events finished result_bytes index
//         ARGV id status finished_ms error_json stats_json result_json memory_peak bytes
//              iteration energy attempt cap budget record_prefix idem_prefix
// `attempt` fences a worker that another took the job from (it could not reach Redis long
// enough for its claim to run out): its outcome is refused ("" = no check, worker-lost).
const char* kFinish = R"lua(
local K = {finished = KEYS[4], index = KEYS[6], queued = KEYS[2], result_bytes = KEYS[5],
           record_prefix = ARGV[14], idem_prefix = ARGV[15]}
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return 'gone' end
if st == 'succeeded' or st == 'failed' or st == 'canceled' then return 'final' end
if ARGV[11] ~= '' and redis.call('HGET', KEYS[1], 'attempts') ~= ARGV[11] then return 'stale' end
make_room(K, tonumber(ARGV[12]), tonumber(ARGV[13]), tonumber(ARGV[8]))
make_final(K, KEYS[1], KEYS[3], ARGV[1], ARGV[3],
           {'status', ARGV[2], 'finished_ms', ARGV[3], 'error', ARGV[4], 'stats', ARGV[5],
            'result', ARGV[6], 'memory_peak', ARGV[7], 'result_bytes', ARGV[8],
            'iteration', ARGV[9], 'energy', ARGV[10]})
redis.call('INCRBY', KEYS[5], ARGV[8])
return 'ok'
)lua";

// REQUEUE KEYS record queued stream events   ARGV id attempt: a job its worker gave back
// (shutdown).
const char* kRequeue = R"lua(
local st = redis.call('HGET', KEYS[1], 'status')
if st ~= 'running' and st ~= 'queued' then return st or 'gone' end
if redis.call('HGET', KEYS[1], 'attempts') ~= ARGV[2] then return 'stale' end
local seq = redis.call('HGET', KEYS[1], 'seq')
redis.call('HSET', KEYS[1], 'status', 'queued', 'stage', '', 'fraction', '0')
local v = redis.call('HINCRBY', KEYS[1], 'version', 1)
redis.call('XADD', KEYS[4], 'MAXLEN', '~', '64', '*', 'v', v)
redis.call('ZADD', KEYS[2], seq, ARGV[1])
redis.call('XADD', KEYS[3], '*', 'job', ARGV[1])
return 'ok'
)lua";

// REMOVE  KEYS finished index queued result_bytes   ARGV id record_prefix idem_prefix
const char* kRemove = R"lua(
local K = {finished = KEYS[1], index = KEYS[2], queued = KEYS[3], result_bytes = KEYS[4],
           record_prefix = ARGV[2], idem_prefix = ARGV[3]}
drop(ARGV[1], K)
return 1
)lua";

RedisCommand eval(const char* script, std::vector<std::string> keys,
                  std::vector<std::string> args) {
  const bool retention = script == kCancel || script == kFinish || script == kRemove;
  RedisCommand c = {"EVAL", retention ? std::string(kRetention) + script : std::string(script),
                    std::to_string(keys.size())};
  for (auto& k : keys) c.push_back(std::move(k));
  for (auto& a : args) c.push_back(std::move(a));
  return c;
}

// A reply that is an error: the store misbehaves (a script failed, a key of another type).
RedisReply checked(RedisReply r, const char* what) {
  if (r.error()) throw std::runtime_error(std::string("redis ") + what + ": " + r.str);
  return r;
}

// A job read from its record: what the job document, listing and results need, without the
// mesh (decoded only to convert a result into a format that was not stored).
class RemoteJob : public Job {
 public:
  RemoteJob(std::string id, JobInput input, Json result_meta)
      : Job(std::move(id), std::move(input)), result_meta(std::move(result_meta)) {}
  const Json result_meta;  // {format, content_type, bytes, formats: {name: type}, primitives}
};

// The record's input field: everything of the input but the mesh.
Json input_record(const JobInput& in, const MeshUpload& upload) {
  Json resources = Json::array();
  for (const auto& [name, data] : upload.resources) resources.push_back(name);
  return {{"format", in.mesh.format},
          {"faces", in.mesh.faces},
          {"vertices", in.mesh.vertices},
          {"upload_bytes", in.upload_bytes},
          {"filename", upload.filename},
          {"content_type", upload.content_type},
          {"resources", resources},
          {"options", in.options_text},
          {"preset", in.options.preset},
          {"idempotency_key", in.idempotency_key},
          {"memory_estimate", in.memory_estimate_bytes},
          {"decode_peak", in.decode_peak_bytes},
          {"max_iterations", in.options.parameterize.solver.max_iterations}};
}

// The job of an HGETALL of its record, or null for an empty reply (no such job).
std::shared_ptr<Job> snapshot(const std::string& id, const RedisReply& hash) {
  if (hash.elements.empty()) return nullptr;
  const Json in = parse_field(hash.field("input"));
  JobInput input;
  if (in.is_object()) {
    input.mesh.format = in.value("format", "unknown");
    input.mesh.faces = in.value("faces", std::size_t{0});
    input.mesh.vertices = in.value("vertices", std::size_t{0});
    input.upload_bytes = in.value("upload_bytes", std::size_t{0});
    input.options_text = in.value("options", "");
    input.options.preset = in.value("preset", "");
    input.idempotency_key = in.value("idempotency_key", "");
    input.memory_estimate_bytes = in.value("memory_estimate", std::size_t{0});
    input.decode_peak_bytes = in.value("decode_peak", std::int64_t{-1});
    input.options.parameterize.solver.max_iterations = in.value("max_iterations", 0);
  }
  input.payload_hash =
      static_cast<std::size_t>(std::strtoull(field_text(hash, "payload_hash").c_str(), nullptr, 10));
  input.synchronous = field_text(hash, "sync") == "1";
  Json meta = parse_field(hash.field("result"));
  auto job = std::make_shared<RemoteJob>(id, std::move(input), meta.is_object() ? meta : Json());
  job->update([&](JobState& s) {
    s.status = JobStatusFromName(field_text(hash, "status")).value_or(JobStatus::kFailed);
    s.stage = field_text(hash, "stage");
    s.iteration = static_cast<int>(hash.field("iteration") ? hash.field("iteration")->as_int() : 0);
    s.energy = std::strtod(field_text(hash, "energy").c_str(), nullptr);
    s.fraction = std::strtod(field_text(hash, "fraction").c_str(), nullptr);
    s.charts_done = std::atoi(field_text(hash, "charts_done").c_str());
    s.charts_queued = std::atoi(field_text(hash, "charts_queued").c_str());
    s.faces_done = std::atoll(field_text(hash, "faces_done").c_str());
    s.faces_total = std::atoll(field_text(hash, "faces_total").c_str());
    s.attempts = static_cast<int>(hash.field("attempts") ? hash.field("attempts")->as_int() : 0);
    s.created = from_ms(hash.field("created_ms") ? hash.field("created_ms")->as_int() : 0);
    if (const RedisReply* r = hash.field("started_ms")) s.started = from_ms(r->as_int());
    if (const RedisReply* r = hash.field("finished_ms")) s.finished = from_ms(r->as_int());
    if (IsFinal(s.status) && s.started == Clock::time_point{}) s.started = s.finished;
    const Json error = parse_field(hash.field("error"));
    if (error.is_object()) s.error = ProblemFromRecord(error);
    if (s.status == JobStatus::kSucceeded) s.stats = parse_field(hash.field("stats"));
    if (const RedisReply* r = hash.field("memory_peak")) s.memory_peak_bytes = r->as_int(-1);
  });
  // The record's own version (every replica counts the same changes), not the snapshot's.
  const std::uint64_t version =
      static_cast<std::uint64_t>(hash.field("version") ? hash.field("version")->as_int() : 0);
  job->update([&](JobState& s) { s.version = version; });
  return job;
}

// The upload of an HGETALL of P:job:ID:input (mesh, res:<name>), named and typed as the
// record's input says (they pick the decoder, as for the request).
MeshUpload upload_from(const RedisReply& input_hash, const Json& record_input) {
  MeshUpload upload;
  if (const RedisReply* mesh = input_hash.field("mesh")) upload.bytes = mesh->str;
  for (std::size_t i = 0; i + 1 < input_hash.elements.size(); i += 2) {
    const std::string& name = input_hash.elements[i].str;
    if (name.rfind("res:", 0) == 0) upload.resources[name.substr(4)] = input_hash.elements[i + 1].str;
  }
  if (record_input.is_object()) {
    upload.filename = record_input.value("filename", "");
    upload.content_type = record_input.value("content_type", "");
  }
  return upload;
}

Problem worker_lost(int attempts) {
  Problem p = MakeProblem(500, "worker-lost", "Worker lost",
                          "the job's worker stopped (killed, or its machine lost) on each of its " +
                              std::to_string(attempts) + " attempts");
  p.extensions["attempts"] = attempts;
  return p;
}

}  // namespace

// A job on one of this replica's workers, for the keeper.
struct RedisJobService::Running {
  std::shared_ptr<Job> job;
  std::string consumer;
  std::string entry;
  std::uint64_t pushed = 0;  // the local version last written to the record
  std::chrono::steady_clock::time_point claimed;
};

namespace {
thread_local RedisConnection* t_worker_conn = nullptr;  // the worker thread's own connection
thread_local const std::string* t_worker_entry = nullptr;
}  // namespace

StatusOr<std::unique_ptr<RedisJobService>> RedisJobService::Open(const ServerConfig& config,
                                                                 ServiceMetrics* metrics) {
  StatusOr<RedisUrl> url = RedisUrl::Parse(config.redis_url);
  if (!url.ok()) return url.status();
  return std::unique_ptr<RedisJobService>(new RedisJobService(config, metrics, *url));
}

RedisJobService::RedisJobService(const ServerConfig& config, ServiceMetrics* metrics,
                                 RedisUrl url)
    : config_(config),
      metrics_(metrics),
      replica_(config.replica_name.empty() ? default_replica_name() : config.replica_name),
      pool_(std::move(url)),
      runner_(config_, [this](Job& job, JobStatus status, std::optional<Problem> error,
                              const char* why) { finish_remote(job, status, std::move(error), why); }) {
  if (config_.role != "api") {
    const int n = config_.worker_count();
    for (int i = 0; i < n; ++i) threads_.emplace_back([this, i] { worker_loop(i); });
    keeper_ = std::thread([this] { keeper_loop(); });
  }
  monitor_ = std::thread([this] { monitor_loop(); });
}

RedisJobService::~RedisJobService() {
  begin_shutdown();
  finish_shutdown(std::chrono::milliseconds(0));
}

std::string RedisJobService::job_key(const std::string& id, const char* part) const {
  return key("job:" + id) + (part ? std::string(":") + part : std::string());
}

std::optional<Problem> RedisJobService::unready() const {
  if (up_) return std::nullopt;
  return MakeProblem(503, "store-unavailable", "Job store unavailable",
                     "Redis at " + pool_.url().host + ":" + std::to_string(pool_.url().port) +
                         " does not answer; retrying");
}

// ------------------------------------------------------------------------------ the API side

long RedisJobService::idle_workers(RedisConnection& conn) const {
  // Each worker replica's heartbeat (monitor_loop): its workers and how many are busy.
  const RedisReply all = conn.command({"HGETALL", key("replicas")});
  long idle = 0;
  const long long now = now_ms();
  for (std::size_t i = 0; i + 1 < all.elements.size(); i += 2) {
    Status depth;
    const Json beat = parse_json_bounded(all.elements[i + 1].str, kMaxRecordDepth, &depth);
    if (!beat.is_object() || now - beat.value("at_ms", 0LL) > 5000) continue;
    idle += std::max(0L, beat.value("workers", 0L) - beat.value("busy", 0L));
  }
  return idle;
}

JobService::Submit RedisJobService::submit(JobInput input, std::shared_ptr<Job>* job,
                                           const MeshUpload* upload) {
  if (!accepting_) return Submit::kShuttingDown;
  if (upload == nullptr) return Submit::kStorageFailed;
  auto conn = pool_.take();
  const std::string id = new_job_id();
  const std::string input_key = job_key(id, "input");
  // The upload first (expiring, in case this replica dies before the job exists), then the
  // record and the queue entry in one script.
  RedisCommand put = {"HSET", input_key, "mesh", upload->bytes};
  for (const auto& [name, data] : upload->resources) {
    put.push_back("res:" + name);
    put.push_back(data);
  }
  const Json record_input = input_record(input, *upload);
  checked(conn->pipeline({put, {"EXPIRE", input_key, "3600"}}).front(), "HSET input");
  const long limit = config_.queue + idle_workers_.load();
  const bool has_key = !input.idempotency_key.empty();
  const std::string created = std::to_string(now_ms());
  const RedisReply r = checked(
      conn->command(eval(kSubmit,
                         {job_key(id), key("queued"), key(kStream), key("index"), key("seq"),
                          key("idem:" + input.idempotency_key), input_key},
                         {id, std::to_string(limit), has_key ? "1" : "0", "604800",
                          key("job:"), created, record_input.dump(),
                          std::to_string(input.payload_hash), input.synchronous ? "1" : "0",
                          input.idempotency_key})),
      "SUBMIT");
  const std::string outcome = r.elements.empty() ? "" : r.elements[0].str;
  if (outcome == "ok") {
    // The record as the script wrote it.
    RedisReply record;
    record.type = RedisReply::kArray;
    for (const std::string& f :
         {std::string("status"), std::string("queued"), std::string("version"), std::string("1"),
          std::string("created_ms"), created, std::string("input"), record_input.dump(),
          std::string("payload_hash"), std::to_string(input.payload_hash), std::string("sync"),
          std::string(input.synchronous ? "1" : "0"), std::string("attempts"), std::string("0")}) {
      RedisReply e;
      e.type = RedisReply::kString;
      e.str = f;
      record.elements.push_back(std::move(e));
    }
    *job = snapshot(id, record);
    log_line("info", "job queued",
             {{"job", id},
              {"format", input.mesh.format},
              {"faces", input.mesh.faces},
              {"bytes", input.upload_bytes},
              {"replica", replica_}});
    return Submit::kAccepted;
  }
  conn->command({"DEL", input_key});
  if (outcome == "full") return Submit::kQueueFull;
  if (outcome == "existing" && r.elements.size() > 1) {
    const std::string other = r.elements[1].str;
    std::shared_ptr<Job> existing = snapshot(other, conn->command({"HGETALL", job_key(other)}));
    if (!existing) return Submit::kStorageFailed;
    if (existing->input().payload_hash != input.payload_hash) return Submit::kIdempotencyConflict;
    *job = existing;
    return Submit::kExisting;
  }
  throw std::runtime_error("redis SUBMIT: unexpected reply");
}

std::shared_ptr<Job> RedisJobService::find(const std::string& id) const {
  auto conn = pool_.take();
  return snapshot(id, checked(conn->command({"HGETALL", job_key(id)}), "HGETALL"));
}

bool RedisJobService::cancel(const std::shared_ptr<Job>& job, CancelReason reason) {
  const Problem p =
      MakeProblem(409, "canceled", "Job canceled",
                  reason == CancelReason::kUser
                      ? "canceled by DELETE while queued"
                      : "canceled while queued: the synchronous request's client left");
  auto conn = pool_.take();
  const RedisReply r = checked(
      conn->command(eval(kCancel,
                         {job_key(job->id()), key("queued"), job_key(job->id(), "events"),
                          key("finished"), key("index"), key("result_bytes")},
                         {job->id(), std::to_string(now_ms()), ProblemRecord(p).dump(),
                          std::to_string(static_cast<int>(reason)), cap_arg(), budget_arg(),
                          key("job:"), key("idem:")})),
      "CANCEL");
  if (r.str == "canceled") {
    log_line("info", "job finished",
             {{"job", job->id()}, {"status", "canceled"}, {"seconds", 0}, {"reason", "canceled"}});
    return true;
  }
  return r.str == "running";
}

bool RedisJobService::cancel_or_delete(const std::shared_ptr<Job>& job) {
  if (cancel(job, CancelReason::kUser)) return true;
  auto conn = pool_.take();
  remove(*conn, job->id());
  return false;
}

void RedisJobService::remove(RedisConnection& conn, const std::string& id) {
  checked(conn.command(eval(kRemove,
                            {key("finished"), key("index"), key("queued"), key("result_bytes")},
                            {id, key("job:"), key("idem:")})),
          "REMOVE");
}

std::vector<JobService::Listed> RedisJobService::list(std::optional<JobStatus> status,
                                                      const std::string& after,
                                                      std::size_t limit, bool* more) const {
  *more = false;
  std::vector<Listed> out;
  auto conn = pool_.take();
  std::string from = "-inf";
  if (!after.empty()) {
    const RedisReply score = conn->command({"ZSCORE", key("index"), after});
    if (score.nil()) return out;
    from = "(" + score.str;
  }
  // Pages of ids in creation order, filtered on their status, until limit + 1 are found.
  std::vector<std::string> chosen;
  for (int pages = 0; pages < 10000 && !*more; ++pages) {
    const RedisReply page = checked(
        conn->command({"ZRANGEBYSCORE", key("index"), from, "+inf", "WITHSCORES", "LIMIT", "0",
                       "256"}),
        "ZRANGEBYSCORE");
    if (page.elements.empty()) break;
    std::vector<RedisCommand> reads;
    for (std::size_t i = 0; i + 1 < page.elements.size(); i += 2) {
      reads.push_back({"HMGET", job_key(page.elements[i].str), "status", "sync"});
    }
    const std::vector<RedisReply> briefs = conn->pipeline(reads);
    for (std::size_t i = 0; i < briefs.size(); ++i) {
      const RedisReply& b = briefs[i];
      if (b.elements.size() < 2 || b.elements[0].nil() || b.elements[1].str == "1") continue;
      if (status && b.elements[0].str != JobStatusName(*status)) continue;
      if (chosen.size() == limit) {
        *more = true;
        break;
      }
      chosen.push_back(page.elements[2 * i].str);
    }
    from = "(" + page.elements[page.elements.size() - 1].str;
    if (page.elements.size() < 512) break;
  }
  // The records of the chosen ones at one moment (MULTI / EXEC): a listing never shows more
  // finished jobs than --max-jobs-kept, as in one process.
  std::vector<RedisReply> records;
  if (!chosen.empty()) {
    std::vector<RedisCommand> reads = {{"MULTI"}};
    for (const std::string& id : chosen) reads.push_back({"HGETALL", job_key(id)});
    reads.push_back({"EXEC"});
    std::vector<RedisReply> replies = conn->pipeline(reads);
    records = std::move(checked(std::move(replies.back()), "EXEC").elements);
  }
  for (std::size_t i = 0; i < records.size(); ++i) {
    std::shared_ptr<Job> job = snapshot(chosen[i], records[i]);
    if (!job) continue;
    JobState s = job->state();
    if (status && s.status != *status) continue;  // changed between the two reads
    out.push_back({job, std::move(s)});
  }
  return out;
}

JobState RedisJobService::wait_change(const Job& job, std::uint64_t seen,
                                      std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  auto conn = pool_.take();
  for (;;) {
    // The record and the newest event id together; then block on events after that id.
    std::vector<RedisReply> r = conn->pipeline(
        {{"HGETALL", job_key(job.id())}, {"XREVRANGE", job_key(job.id(), "events"), "+", "-",
                                          "COUNT", "1"}});
    std::shared_ptr<Job> now = snapshot(job.id(), r[0]);
    if (!now) {
      // Deleted meanwhile: the last state seen, final, so that waits and streams end.
      JobState gone = job.state();
      gone.status = JobStatus::kCanceled;
      gone.finished = Clock::now();
      gone.error = MakeProblem(404, "job-not-found", "Job not found", "the job was deleted");
      gone.version = seen + 1;
      return gone;
    }
    JobState s = now->state();
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (s.version != seen || IsFinal(s.status) || left.count() <= 0) return s;
    const std::string last =
        r[1].elements.empty() ? std::string("0-0") : r[1].elements[0].elements[0].str;
    const long block = std::max(1L, std::min(1000L, static_cast<long>(left.count())));
    conn->command({"XREAD", "COUNT", "1", "BLOCK", std::to_string(block), "STREAMS",
                   job_key(job.id(), "events"), last});
  }
}

Json RedisJobService::result_meta(const Job& job) const {
  const Json& known = static_cast<const RemoteJob&>(job).result_meta;
  if (known.is_object()) return known;
  // A snapshot taken before the job succeeded (a synchronous wait, an event stream).
  auto conn = pool_.take();
  const RedisReply r = conn->command({"HGET", job_key(job.id()), "result"});
  return parse_field(&r);
}

StatusOr<JobService::Result> RedisJobService::result(const Job& job, const JobState& state,
                                                     const std::string& requested) const {
  const Json meta = result_meta(job);
  if (!meta.is_object()) return IoError("the job's result is not stored");
  const std::string own = meta.value("format", "");
  const std::string want = lower(requested);
  Result out;
  out.parameterized_primitives = meta.value("primitives", -1);
  auto conn = pool_.take();
  const Json formats = meta.value("formats", Json::object());
  if (want.empty() || want == own || formats.contains(want)) {
    // Stored as it is sent: no decode.
    const bool is_own = want.empty() || want == own;
    const RedisReply bytes = conn->command(
        {"HGET", job_key(job.id(), "result"), is_own ? std::string("default") : "fmt:" + want});
    if (bytes.nil()) return IoError("the job's result has expired");
    auto asset = std::make_shared<EncodedAsset>();
    asset->format = is_own ? own : want;
    asset->content_type = is_own ? meta.value("content_type", "")
                                 : formats[want].get<std::string>();
    asset->bytes = bytes.str;
    out.asset = asset;
    return out;
  }
  // Another format: the input decoded again and the solve rebuilt from the stored result, as a
  // --data-dir restart does, then converted.
  std::vector<RedisReply> r = conn->pipeline({{"HGETALL", job_key(job.id(), "input")},
                                              {"HGETALL", job_key(job.id(), "result")},
                                              {"HGET", job_key(job.id()), "input"}});
  const MeshUpload upload = upload_from(r[0], parse_field(&r[2]));
  JobInput input;
  if (std::optional<Problem> p = rebuild_input(upload, job.input().options_text, &input)) {
    return IoError("the job's input no longer decodes: " + p->detail);
  }
  const RedisReply* def = r[1].field("default");
  if (def == nullptr) return IoError("the job's result has expired");
  EncodedAsset stored;
  stored.format = own;
  stored.content_type = meta.value("content_type", "");
  stored.bytes = def->str;
  std::vector<Vec2d> uv;
  if (const RedisReply* u = r[1].field("uv"); u != nullptr && !DecodeUv(u->str, &uv)) {
    return IoError("the job's stored UVs are truncated");
  }
  StatusOr<SolvedMesh> solved = solved_from_result(input.mesh, stored, state.stats, std::move(uv));
  if (!solved.ok()) return solved.status();
  Job full(job.id(), std::move(input));
  JobState s = state;
  s.result = std::make_shared<const EncodedAsset>(std::move(stored));
  s.solved = std::make_shared<const SolvedMesh>(std::move(solved).value());
  return JobService::result(full, s, requested);
}

int RedisJobService::queue_position(const Job& job) const {
  auto conn = pool_.take();
  const RedisReply r = conn->command({"ZRANK", key("queued"), job.id()});
  return r.type == RedisReply::kInteger ? static_cast<int>(r.integer) : -1;
}

void RedisJobService::extend_job_json(const Job& job, const JobState& s, Json* doc) const {
  (*doc)["attempts"] = s.attempts;
  if (s.status != JobStatus::kSucceeded) return;
  const Json meta = result_meta(job);
  if (meta.is_object()) {
    (*doc)["result"] = {{"format", meta.value("format", "")},
                        {"content_type", meta.value("content_type", "")},
                        {"bytes", meta.value("bytes", std::size_t{0})}};
  }
}

std::map<std::string, long> RedisJobService::count_by_status() const {
  std::map<std::string, long> counts;
  for (JobStatus s : {JobStatus::kQueued, JobStatus::kRunning, JobStatus::kSucceeded,
                      JobStatus::kFailed, JobStatus::kCanceled}) {
    counts[JobStatusName(s)] = 0;
  }
  try {
    auto conn = pool_.take();
    const RedisReply ids = conn->command({"ZRANGE", key("index"), "0", "-1"});
    for (std::size_t at = 0; at < ids.elements.size(); at += 512) {
      std::vector<RedisCommand> reads;
      for (std::size_t i = at; i < std::min(ids.elements.size(), at + 512); ++i) {
        reads.push_back({"HGET", job_key(ids.elements[i].str), "status"});
      }
      for (const RedisReply& r : conn->pipeline(reads)) {
        if (!r.nil() && counts.count(r.str)) ++counts[r.str];
      }
    }
  } catch (const std::exception&) {
    // Redis down: the gauges read 0 and unfold_redis_up says why.
  }
  return counts;
}

std::string RedisJobService::render_metrics() const {
  auto gauge = [](const char* name, const char* help, const std::string& value) {
    return std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " gauge\n" + name +
           " " + value + "\n";
  };
  auto counter = [](const char* name, const char* help, long value) {
    return std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " counter\n" + name +
           " " + std::to_string(value) + "\n";
  };
  return gauge("unfold_redis_up", "Whether Redis answered the last ping (1) or not (0).",
               up_ ? "1" : "0") +
         gauge("unfold_redis_rtt_seconds", "Round-trip time of the last ping to Redis.",
               std::to_string(static_cast<double>(rtt_us_.load()) / 1e6)) +
         gauge("unfold_redis_queue_length", "Jobs queued in Redis, not yet started (all replicas).",
               std::to_string(queued_.load())) +
         gauge("unfold_redis_pending",
               "Stream entries claimed by a worker and not yet acknowledged (all replicas).",
               std::to_string(pending_.load())) +
         counter("unfold_redis_reclaimed_total",
                 "Jobs this replica took over from a worker that stopped refreshing its claim.",
                 reclaimed_total_.load()) +
         counter("unfold_redis_attempts_total", "Job runs this replica's workers started.",
                 attempts_total_.load()) +
         counter("unfold_redis_worker_lost_total",
                 "Jobs this replica failed as worker-lost (past --max-attempts).",
                 worker_lost_total_.load());
}

// ------------------------------------------------------------------------------ the workers

bool RedisJobService::may_reclaim() const {
  if (!up_) return false;
  const auto since = std::chrono::steady_clock::time_point(
      std::chrono::steady_clock::duration(up_since_.load()));
  const auto grace = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(config_.claim_timeout_s + 2.5));
  return std::chrono::steady_clock::now() - since >= grace;
}

void RedisJobService::worker_loop(int index) {
  platform::configure_solver_thread();
  const std::string consumer = replica_ + "-" + std::to_string(index);
  RedisConnection conn(pool_.url());
  t_worker_conn = &conn;
  bool group = false;
  auto next_reclaim = std::chrono::steady_clock::now();
  const std::string min_idle =
      std::to_string(static_cast<long long>(config_.claim_timeout_s * 1000));
  while (!stopping_) {
    try {
      if (!taking_) {
        std::unique_lock<std::mutex> lock(mu_);
        stop_cv_.wait_for(lock, std::chrono::milliseconds(200));
        continue;
      }
      if (!group) {
        const RedisReply r =
            conn.command({"XGROUP", "CREATE", key(kStream), kGroup, "0", "MKSTREAM"});
        if (r.error() && r.str.rfind("BUSYGROUP", 0) != 0) throw std::runtime_error(r.str);
        group = true;
      }
      // An entry whose worker stopped refreshing its claim first, then a new one. Not until
      // Redis has been up for a claim timeout and the keepers' reconnect: after an outage every
      // entry looks idle, its worker alive but unable to refresh it.
      // At most once a second per worker, and at once after a job.
      const auto now = std::chrono::steady_clock::now();
      const bool look = may_reclaim() && now >= next_reclaim;
      const RedisReply claimed =
          look ? conn.command({"XAUTOCLAIM", key(kStream), kGroup, consumer, min_idle, "0-0",
                               "COUNT", "1"})
               : RedisReply();
      if (look) next_reclaim = now + std::chrono::seconds(1);
      if (claimed.error()) {
        if (claimed.str.rfind("NOGROUP", 0) == 0) group = false;
        throw std::runtime_error(claimed.str);
      }
      std::string entry, id;
      bool reclaimed = false;
      if (claimed.elements.size() >= 2) {
        for (const RedisReply& e : claimed.elements[1].elements) {
          if (e.elements.size() == 2 && e.elements[1].field("job")) {
            entry = e.elements[0].str;
            id = e.elements[1].field("job")->str;
            reclaimed = true;
          }
        }
      }
      if (entry.empty()) {
        const RedisReply fresh =
            conn.command({"XREADGROUP", "GROUP", kGroup, consumer, "COUNT", "1", "BLOCK",
                          "1000", "STREAMS", key(kStream), ">"});
        if (fresh.error()) {
          if (fresh.str.rfind("NOGROUP", 0) == 0) group = false;
          throw std::runtime_error(fresh.str);
        }
        // [[stream, [[entry, [job, id]]]]]
        if (!fresh.elements.empty() && fresh.elements[0].elements.size() == 2 &&
            !fresh.elements[0].elements[1].elements.empty()) {
          const RedisReply& e = fresh.elements[0].elements[1].elements[0];
          if (e.elements.size() == 2 && e.elements[1].field("job")) {
            entry = e.elements[0].str;
            id = e.elements[1].field("job")->str;
          }
        }
      }
      if (entry.empty()) continue;
      process(conn, index, consumer, entry, id, reclaimed);
      next_reclaim = std::chrono::steady_clock::now();
    } catch (const BackendUnavailable&) {
      group = false;
      std::unique_lock<std::mutex> lock(mu_);
      stop_cv_.wait_for(lock, std::chrono::milliseconds(250));
    } catch (const std::exception& e) {
      log_line("warn", "redis worker error", {{"consumer", consumer}, {"error", e.what()}});
      std::unique_lock<std::mutex> lock(mu_);
      stop_cv_.wait_for(lock, std::chrono::milliseconds(500));
    }
  }
  t_worker_conn = nullptr;
}

void RedisJobService::acknowledge(RedisConnection& conn, const std::string& entry) {
  conn.pipeline({{"XACK", key(kStream), kGroup, entry}, {"XDEL", key(kStream), entry}});
}

void RedisJobService::process(RedisConnection& conn, int index, const std::string& consumer,
                              const std::string& entry, const std::string& id, bool reclaimed) {
  // The delivery count is the attempt (1 for an entry read as new).
  long long attempt = 1;
  if (reclaimed) {
    const RedisReply pending =
        conn.command({"XPENDING", key(kStream), kGroup, entry, entry, "1"});
    if (!pending.elements.empty() && pending.elements[0].elements.size() >= 4) {
      attempt = pending.elements[0].elements[3].as_int(1);
    }
  }
  ++attempts_total_;
  if (reclaimed) {
    ++reclaimed_total_;
    log_line("warn", "job reclaimed",
             {{"job", id}, {"attempt", attempt}, {"consumer", consumer}});
  }
  if (attempt > config_.max_attempts) {
    const int lost = static_cast<int>(attempt - 1);
    conn.command(eval(kFinish,
                      {job_key(id), key("queued"), job_key(id, "events"), key("finished"),
                       key("result_bytes"), key("index")},
                      {id, "failed", std::to_string(now_ms()),
                       ProblemRecord(worker_lost(lost)).dump(), "", "", "-1", "0", "0", "0", "",
                       cap_arg(), budget_arg(), key("job:"), key("idem:")}));
    ++worker_lost_total_;
    metrics_->observe_job("failed", 0, 0);
    log_line("warn", "job finished",
             {{"job", id}, {"status", "failed"}, {"reason", "worker_lost"}, {"attempts", lost}});
    acknowledge(conn, entry);
    return;
  }
  const RedisReply start = checked(
      conn.command(eval(kStart, {job_key(id), key("queued"), job_key(id, "events")},
                        {id, std::to_string(now_ms()), std::to_string(attempt), consumer})),
      "START");
  if (start.str != "run") {
    acknowledge(conn, entry);  // canceled while queued, or deleted
    return;
  }
  std::vector<RedisReply> r =
      conn.pipeline({{"HGETALL", job_key(id)}, {"HGETALL", job_key(id, "input")}});
  std::shared_ptr<Job> record = snapshot(id, r[0]);
  if (!record) {
    acknowledge(conn, entry);
    return;
  }
  const MeshUpload upload = upload_from(r[1], parse_field(r[0].field("input")));
  JobInput input;
  std::optional<Problem> problem =
      r[1].elements.empty()
          ? std::optional<Problem>(MakeProblem(500, "internal", "Internal error",
                                               "the job's input is no longer stored"))
          : rebuild_input(upload, record->input().options_text, &input);
  input.idempotency_key = record->input().idempotency_key;
  input.payload_hash = record->input().payload_hash;
  input.synchronous = record->input().synchronous;
  input.memory_estimate_bytes = record->input().memory_estimate_bytes;
  input.decode_peak_bytes = record->input().decode_peak_bytes;
  auto job = std::make_shared<Job>(id, std::move(input));
  const JobState rs = record->state();
  job->update([&](JobState& s) {
    s.created = rs.created;
    s.attempts = static_cast<int>(attempt);
  });
  auto running = std::make_shared<Running>();
  running->job = job;
  running->consumer = consumer;
  running->entry = entry;
  running->pushed = job->state().version;
  running->claimed = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mu_);
    running_[index] = running;
    ++busy_;
  }
  t_worker_entry = &entry;
  if (problem) {
    finish_remote(*job, JobStatus::kFailed, problem, "invalid_input");
  } else {
    runner_.run(*job);
  }
  t_worker_entry = nullptr;
  {
    std::lock_guard<std::mutex> lock(mu_);
    running_.erase(index);
    --busy_;
  }
  idle_cv_.notify_all();
}

// The final state into Redis (the result first, then the record and its events in one
// script), then the entry acknowledged. Retried while Redis is away; a worker stopped before
// it could store gives its entry up to another worker (the claim runs out).
void RedisJobService::finish_remote(Job& job, JobStatus status, std::optional<Problem> error,
                                    const char* why) {
  RedisConnection& conn = *t_worker_conn;
  const std::string entry = t_worker_entry ? *t_worker_entry : std::string();
  const std::string id = job.id();
  if (job.cancel_reason() == CancelReason::kSuperseded) {
    log_line("warn", "job run dropped",
             {{"job", id}, {"attempt", job.state().attempts},
              {"reason", "another worker took the job over while this one was cut off from Redis"}});
    return;
  }
  if (status == JobStatus::kCanceled && job.cancel_reason() == CancelReason::kShutdown) {
    // This replica stops: the job goes back to the queue, for another worker at once.
    try {
      const RedisReply r = conn.command(
          eval(kRequeue, {job_key(id), key("queued"), key(kStream), job_key(id, "events")},
               {id, std::to_string(job.state().attempts)}));
      if (r.str == "ok") acknowledge(conn, entry);
      log_line("info", "job given back", {{"job", id}, {"reason", "shutdown"}});
    } catch (const std::exception& e) {
      log_line("warn", "job left to be reclaimed", {{"job", id}, {"error", e.what()}});
    }
    return;
  }
  double seconds = 0;
  job.update([&](JobState& s) {
    s.status = status;
    s.finished = Clock::now();
    if (s.started == Clock::time_point{}) s.started = s.finished;
    s.error = error;
    seconds = seconds_between(s.started, s.finished);
    if (status == JobStatus::kSucceeded) s.fraction = 1;
  });
  const JobState s = job.state();
  std::vector<RedisCommand> puts;
  Json meta;
  std::size_t bytes = 0;
  if (status == JobStatus::kSucceeded && s.result) {
    const std::string rk = job_key(id, "result");
    RedisCommand put = {"HSET", rk, "default", s.result->bytes};
    bytes += s.result->bytes.size();
    Json formats = Json::object();
    if (s.solved && !s.solved->asset && s.solved->encoded.empty()) {
      put.push_back("uv");
      put.push_back(EncodeUv(s.solved->uv));
    }
    if (s.solved) {
      for (const auto& [format, asset] : s.solved->encoded) {
        if (format == s.result->format) continue;
        put.push_back("fmt:" + format);
        put.push_back(asset.bytes);
        formats[format] = asset.content_type;
        bytes += asset.bytes.size();
      }
    }
    puts.push_back(std::move(put));
    const std::string ttl = std::to_string(static_cast<long long>(config_.result_ttl_s * 2 + 3600));
    puts.push_back({"EXPIRE", rk, ttl});
    puts.push_back({"EXPIRE", job_key(id, "input"), ttl});
    meta = {{"format", s.result->format},
            {"content_type", s.result->content_type},
            {"bytes", s.result->bytes.size()},
            {"formats", formats},
            {"primitives", s.solved && s.solved->asset ? s.solved->parameterized_primitives : -1}};
  }
  const RedisCommand finish =
      eval(kFinish,
           {job_key(id), key("queued"), job_key(id, "events"), key("finished"),
            key("result_bytes"), key("index")},
           {id, JobStatusName(status), std::to_string(to_ms(s.finished)),
            s.error ? ProblemRecord(*s.error).dump() : "",
            status == JobStatus::kSucceeded
                ? s.stats.dump(-1, ' ', false, Json::error_handler_t::replace)
                : "",
            meta.is_null() ? "" : meta.dump(), std::to_string(s.memory_peak_bytes),
            std::to_string(bytes), std::to_string(s.iteration), num(s.energy),
            std::to_string(s.attempts), cap_arg(), budget_arg(), key("job:"), key("idem:")});
  auto backoff = std::chrono::milliseconds(100);
  for (int attempt = 0;; ++attempt) {
    try {
      for (const RedisReply& r : conn.pipeline(puts)) checked(r, "HSET result");
      const RedisReply done = checked(conn.command(finish), "FINISH");
      if (done.str == "stale") {
        log_line("warn", "job run dropped",
                 {{"job", id}, {"attempt", s.attempts},
                  {"reason", "another worker took the job over while this one was cut off "
                             "from Redis"}});
        return;  // the result hash is the other attempt's to write (same bytes)
      }
      acknowledge(conn, entry);
      break;
    } catch (const std::exception& e) {
      if (stopping_) {
        log_line("warn", "job left to be reclaimed", {{"job", id}, {"error", e.what()}});
        return;
      }
      if (attempt == 0) {
        log_line("warn", "cannot store the job's result; retrying",
                 {{"job", id}, {"error", e.what()}});
      }
      std::unique_lock<std::mutex> lock(mu_);
      stop_cv_.wait_for(lock, backoff);
      backoff = std::min(std::chrono::milliseconds(2000), backoff * 2);
    }
  }
  metrics_->observe_job(JobStatusName(status), seconds,
                        static_cast<long>(job.input().mesh.faces));
  if (s.memory_peak_bytes >= 0) {
    metrics_->observe_job_memory(s.memory_peak_bytes, job.input().memory_estimate_bytes);
  }
  Json fields = {{"job", id},
                 {"status", JobStatusName(status)},
                 {"seconds", seconds},
                 {"reason", why},
                 {"attempt", s.attempts}};
  if (s.error) fields["error"] = s.error->detail;
  log_line(status == JobStatus::kFailed ? "warn" : "info", "job finished", fields);
}

void RedisJobService::keeper_loop() {
  const auto claim_every = std::chrono::milliseconds(
      std::max(200L, static_cast<long>(config_.claim_timeout_s * 1000 / 4)));
  RedisConnection conn(pool_.url());
  while (!stopping_) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      stop_cv_.wait_for(lock, std::chrono::milliseconds(100));
    }
    std::vector<std::shared_ptr<Running>> jobs;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (const auto& [index, r] : running_) jobs.push_back(r);
    }
    if (jobs.empty()) continue;
    try {
      // Per job: its progress when it changed, then what the record says of it (a cancel, and
      // whose attempt it is).
      std::vector<RedisCommand> commands;
      for (const auto& r : jobs) {
        const JobState s = r->job->state();
        const std::string id = r->job->id();
        if (s.status == JobStatus::kRunning && s.version != r->pushed) {
          commands.push_back(eval(kProgress, {job_key(id), job_key(id, "events")},
                                  {s.stage, std::to_string(s.iteration), num(s.energy),
                                   num(s.fraction), std::to_string(s.attempts), std::to_string(s.charts_done),
                                   std::to_string(s.charts_queued), std::to_string(s.faces_done),
                                   std::to_string(s.faces_total)}));
          r->pushed = s.version;
        } else {
          commands.push_back({"PING"});
        }
        commands.push_back({"HMGET", job_key(id), "cancel", "attempts", "status"});
      }
      const std::vector<RedisReply> replies = conn.pipeline(commands);
      std::vector<RedisCommand> claims;
      const auto now = std::chrono::steady_clock::now();
      for (std::size_t i = 0; i < jobs.size(); ++i) {
        Running& r = *jobs[i];
        const RedisReply& fields = replies[2 * i + 1];
        if (fields.elements.size() < 3) continue;
        const bool gone = fields.elements[2].nil();
        const bool mine = !gone && fields.elements[1].as_int(-1) == r.job->state().attempts;
        if (!mine) {
          // Deleted, or another worker's attempt now: this run's outcome would be refused.
          r.job->request_cancel(CancelReason::kSuperseded);
          continue;
        }
        if (const std::string& cancel = fields.elements[0].str; !cancel.empty()) {
          r.job->request_cancel(std::atoi(cancel.c_str()) ==
                                        static_cast<int>(CancelReason::kClientGone)
                                    ? CancelReason::kClientGone
                                    : CancelReason::kUser);
        }
        if (now - r.claimed >= claim_every) {
          // Keeps the entry's idle time short: nobody reclaims a job that is running.
          claims.push_back({"XCLAIM", key(kStream), kGroup, r.consumer, "0", r.entry, "JUSTID"});
          r.claimed = now;
        }
      }
      if (!claims.empty()) conn.pipeline(claims);
    } catch (const std::exception&) {
      // Redis away: the jobs run on; their claims are refreshed once it is back.
    }
  }
}

void RedisJobService::monitor_loop() {
  RedisConnection conn(pool_.url());
  auto next_evict = std::chrono::steady_clock::now();
  while (!stopping_) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      const RedisReply pong = conn.command({"PING"});
      rtt_us_ = std::chrono::duration_cast<std::chrono::microseconds>(
                    std::chrono::steady_clock::now() - t0)
                    .count();
      if (!up_ && !pong.error()) {
        log_line("info", "redis connected", {{"replica", replica_}});
        up_since_ = std::chrono::steady_clock::now().time_since_epoch().count();
      }
      up_ = !pong.error();
      idle_workers_ = idle_workers(conn);
      std::vector<RedisCommand> c = {{"ZCARD", key("queued")},
                                     {"XPENDING", key(kStream), kGroup}};
      if (config_.role != "api") {
        c.push_back({"HSET", key("replicas"), replica_,
                     Json({{"role", config_.role},
                           {"workers", static_cast<long>(threads_.size())},
                           {"busy", busy_.load()},
                           {"at_ms", now_ms()}})
                         .dump()});
      }
      const std::vector<RedisReply> r = conn.pipeline(c);
      queued_ = static_cast<long>(r[0].as_int());
      pending_ = r[1].type == RedisReply::kArray && !r[1].elements.empty()
                     ? static_cast<long>(r[1].elements[0].as_int())
                     : 0;
      if (std::chrono::steady_clock::now() >= next_evict) {
        evict_expired(conn);
        next_evict = std::chrono::steady_clock::now() + std::chrono::seconds(1);
      }
    } catch (const BackendUnavailable& e) {
      if (up_) log_line("warn", "redis unreachable", {{"replica", replica_}, {"error", e.what()}});
      up_ = false;
    } catch (const std::exception& e) {
      log_line("warn", "redis monitor error", {{"error", e.what()}});
    }
    std::unique_lock<std::mutex> lock(mu_);
    stop_cv_.wait_for(lock, std::chrono::milliseconds(up_ ? 500 : 200));
  }
  if (config_.role != "api") {
    try {
      conn.command({"HDEL", key("replicas"), replica_});
    } catch (const std::exception&) {
    }
  }
}

// Finished jobs older than --result-ttl-s, across every replica's jobs (the count and bytes
// caps are kept by the scripts that make a job final).
void RedisJobService::evict_expired(RedisConnection& conn) {
  const long long cutoff = now_ms() - static_cast<long long>(config_.result_ttl_s * 1000);
  const RedisReply old = conn.command(
      {"ZRANGEBYSCORE", key("finished"), "-inf", std::to_string(cutoff), "LIMIT", "0", "256"});
  for (const RedisReply& id : old.elements) remove(conn, id.str);
}

// ------------------------------------------------------------------------------ shutdown

void RedisJobService::begin_shutdown() {
  // Queued jobs stay queued in Redis for the other replicas (and this one after a restart).
  accepting_ = false;
  taking_ = false;
}

void RedisJobService::finish_shutdown(std::chrono::milliseconds grace) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (threads_.empty() && !monitor_.joinable()) return;
    idle_cv_.wait_for(lock, grace, [&] { return busy_ == 0; });
    // Running jobs go back to the queue (finish_remote, CancelReason::kShutdown).
    for (const auto& [index, r] : running_) r->job->request_cancel(CancelReason::kShutdown);
    idle_cv_.wait_for(lock, std::chrono::seconds(5), [&] { return busy_ == 0; });
    stopping_ = true;
  }
  stop_cv_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  if (keeper_.joinable()) keeper_.join();
  if (monitor_.joinable()) monitor_.join();
}

}  // namespace unfold::service
