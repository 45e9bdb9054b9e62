#include "redis_client.h"

#include <hiredis/hiredis.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <thread>

#include "jobs.h"

namespace unfold::service {
namespace {

timeval to_timeval(std::chrono::milliseconds ms) {
  timeval tv;
  tv.tv_sec = static_cast<long>(ms.count() / 1000);
  tv.tv_usec = static_cast<long>((ms.count() % 1000) * 1000);
  return tv;
}

RedisReply convert(const redisReply* r) {
  RedisReply out;
  switch (r->type) {
    case REDIS_REPLY_STRING:
      out.type = RedisReply::kString;
      out.str.assign(r->str, r->len);
      break;
    case REDIS_REPLY_STATUS:
      out.type = RedisReply::kStatus;
      out.str.assign(r->str, r->len);
      break;
    case REDIS_REPLY_ERROR:
      out.type = RedisReply::kError;
      out.str.assign(r->str, r->len);
      break;
    case REDIS_REPLY_INTEGER:
      out.type = RedisReply::kInteger;
      out.integer = r->integer;
      break;
    case REDIS_REPLY_ARRAY:
      out.type = RedisReply::kArray;
      out.elements.reserve(r->elements);
      for (std::size_t i = 0; i < r->elements; ++i) out.elements.push_back(convert(r->element[i]));
      break;
    default:
      out.type = RedisReply::kNil;
  }
  return out;
}

bool all_digits(const std::string& s) {
  return !s.empty() && s.size() <= 18 &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

StatusOr<RedisUrl> RedisUrl::Parse(const std::string& url) {
  const std::string scheme = "redis://";
  if (url.rfind(scheme, 0) != 0) return InvalidArgument("redis URL must start with redis://");
  std::string rest = url.substr(scheme.size());
  RedisUrl out;
  if (const std::size_t at = rest.rfind('@'); at != std::string::npos) {
    std::string auth = rest.substr(0, at);
    rest = rest.substr(at + 1);
    // ":password" or "user:password" (the user is ignored: Redis 5 AUTH takes a password).
    const std::size_t colon = auth.find(':');
    out.password = colon == std::string::npos ? auth : auth.substr(colon + 1);
  }
  if (const std::size_t slash = rest.find('/'); slash != std::string::npos) {
    const std::string db = rest.substr(slash + 1);
    rest = rest.substr(0, slash);
    if (!db.empty()) {
      if (!all_digits(db) || std::stol(db) > 1000) return InvalidArgument("redis URL: bad db '" + db + "'");
      out.db = static_cast<int>(std::stol(db));
    }
  }
  if (const std::size_t colon = rest.rfind(':'); colon != std::string::npos) {
    const std::string port = rest.substr(colon + 1);
    if (!all_digits(port) || std::stol(port) < 1 || std::stol(port) > 65535) {
      return InvalidArgument("redis URL: bad port '" + port + "'");
    }
    out.port = static_cast<int>(std::stol(port));
    rest = rest.substr(0, colon);
  }
  if (rest.empty()) return InvalidArgument("redis URL: no host");
  out.host = rest;
  return out;
}

long long RedisReply::as_int(long long fallback) const {
  if (type == kInteger) return integer;
  if (type == kString || type == kStatus) {
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(str.c_str(), &end, 10);
    if (!str.empty() && *end == '\0' && errno == 0) return v;
  }
  return fallback;
}

const RedisReply* RedisReply::field(const std::string& name) const {
  for (std::size_t i = 0; i + 1 < elements.size(); i += 2) {
    if (elements[i].str == name) return &elements[i + 1];
  }
  return nullptr;
}

RedisConnection::~RedisConnection() {
  if (ctx_ != nullptr) redisFree(ctx_);
}

void RedisConnection::drop(const std::string& why) {
  if (ctx_ != nullptr) {
    redisFree(ctx_);
    ctx_ = nullptr;
  }
  backoff_ = std::min(std::chrono::milliseconds(2000),
                      backoff_.count() == 0 ? std::chrono::milliseconds(50) : backoff_ * 2);
  retry_at_ = std::chrono::steady_clock::now() + backoff_;
  throw BackendUnavailable("Redis at " + url_.host + ":" + std::to_string(url_.port) +
                           " unreachable: " + why);
}

void RedisConnection::connect() {
  if (ctx_ != nullptr) return;
  if (std::chrono::steady_clock::now() < retry_at_) {
    throw BackendUnavailable("Redis at " + url_.host + ":" + std::to_string(url_.port) +
                             " unreachable (retrying)");
  }
  fresh_ = true;
  ctx_ = redisConnectWithTimeout(url_.host.c_str(), url_.port,
                                 to_timeval(std::chrono::milliseconds(1000)));
  if (ctx_ == nullptr) drop("out of memory");
  if (ctx_->err != 0) drop(ctx_->errstr);
  redisSetTimeout(ctx_, to_timeval(kReplyTimeout));
  std::vector<RedisCommand> setup;
  if (!url_.password.empty()) setup.push_back({"AUTH", url_.password});
  if (url_.db != 0) setup.push_back({"SELECT", std::to_string(url_.db)});
  for (const RedisCommand& c : setup) {
    std::vector<const char*> argv;
    std::vector<std::size_t> lens;
    for (const std::string& a : c) {
      argv.push_back(a.data());
      lens.push_back(a.size());
    }
    auto* r = static_cast<redisReply*>(
        redisCommandArgv(ctx_, static_cast<int>(argv.size()), argv.data(), lens.data()));
    if (r == nullptr) drop(ctx_->errstr);
    const bool failed = r->type == REDIS_REPLY_ERROR;
    const std::string message = failed ? std::string(r->str, r->len) : "";
    freeReplyObject(r);
    if (failed) drop(c[0] + " refused: " + message);
  }
  backoff_ = std::chrono::milliseconds(0);
}

RedisReply RedisConnection::command(const RedisCommand& args) {
  std::vector<RedisReply> out = pipeline({args});
  return std::move(out.front());
}

std::vector<RedisReply> RedisConnection::pipeline(const std::vector<RedisCommand>& commands) {
  fresh_ = false;
  connect();
  if (fresh_) return send(commands);
  try {
    return send(commands);
  } catch (const BackendUnavailable&) {
    // An idle connection Redis closed (a restart, an idle timeout): once more on a new one.
    retry_at_ = {};
    backoff_ = std::chrono::milliseconds(0);
    connect();
    return send(commands);
  }
}

std::vector<RedisReply> RedisConnection::send(const std::vector<RedisCommand>& commands) {
  for (const RedisCommand& c : commands) {
    std::vector<const char*> argv;
    std::vector<std::size_t> lens;
    argv.reserve(c.size());
    lens.reserve(c.size());
    for (const std::string& a : c) {
      argv.push_back(a.data());
      lens.push_back(a.size());
    }
    if (redisAppendCommandArgv(ctx_, static_cast<int>(argv.size()), argv.data(), lens.data()) !=
        REDIS_OK) {
      drop(ctx_->errstr);
    }
  }
  std::vector<RedisReply> out;
  out.reserve(commands.size());
  for (std::size_t i = 0; i < commands.size(); ++i) {
    void* raw = nullptr;
    if (redisGetReply(ctx_, &raw) != REDIS_OK || raw == nullptr) {
      drop(ctx_->err != 0 ? ctx_->errstr : "no reply");
    }
    out.push_back(convert(static_cast<redisReply*>(raw)));
    freeReplyObject(raw);
  }
  return out;
}

RedisPool::Lease RedisPool::take() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!idle_.empty()) {
      std::unique_ptr<RedisConnection> c = std::move(idle_.back());
      idle_.pop_back();
      return Lease(this, std::move(c));
    }
  }
  return Lease(this, std::make_unique<RedisConnection>(url_));
}

void RedisPool::give_back(std::unique_ptr<RedisConnection> c) {
  if (!c->connected()) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (idle_.size() < 32) idle_.push_back(std::move(c));
}

}  // namespace unfold::service
