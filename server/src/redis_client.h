// A small synchronous Redis client on hiredis for the replicas mode (redis_jobs.h): a URL,
// one connection per thread (taken from a pool), binary-safe commands and pipelines, and
// reconnection with backoff. Any failure to reach Redis throws BackendUnavailable (jobs.h);
// an error reply is returned as a reply of type kError for the caller to judge.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "unfold/status.h"

struct redisContext;

namespace unfold::service {

struct RedisUrl {
  std::string host = "127.0.0.1";
  int port = 6379;
  std::string password;  // "" = no AUTH
  int db = 0;
  // redis://[:password@]host[:port][/db]
  static StatusOr<RedisUrl> Parse(const std::string& url);
};

struct RedisReply {
  enum Type { kNil, kString, kStatus, kInteger, kArray, kError } type = kNil;
  std::string str;        // kString, kStatus, kError
  long long integer = 0;  // kInteger
  std::vector<RedisReply> elements;

  bool nil() const { return type == kNil; }
  bool error() const { return type == kError; }
  // The string of a kString / kStatus reply, or "" (kNil).
  const std::string& text() const { return str; }
  // An integer reply, or a string of digits (HGET of a counter).
  long long as_int(long long fallback = 0) const;
  // A flat array of name, value, name, value... (HGETALL) as pairs looked up by name.
  const RedisReply* field(const std::string& name) const;
};

using RedisCommand = std::vector<std::string>;

class RedisConnection {
 public:
  explicit RedisConnection(RedisUrl url) : url_(std::move(url)) {}
  ~RedisConnection();
  RedisConnection(const RedisConnection&) = delete;
  RedisConnection& operator=(const RedisConnection&) = delete;

  // Throws BackendUnavailable when Redis cannot be reached (the connection is dropped and made
  // again on the next call, at most once per backoff interval: 50 ms doubling to 2 s). A
  // connection that worked before and fails on first use (Redis restarted while it sat idle) is
  // made again at once and the commands sent once more.
  RedisReply command(const RedisCommand& args);
  // Several commands in one round trip; their replies in order.
  std::vector<RedisReply> pipeline(const std::vector<RedisCommand>& commands);
  bool connected() const { return ctx_ != nullptr; }

  // Replies that take longer than this fail (blocking commands must block for less).
  static constexpr std::chrono::milliseconds kReplyTimeout{5000};

 private:
  void connect();
  std::vector<RedisReply> send(const std::vector<RedisCommand>& commands);
  void drop(const std::string& why);
  const RedisUrl url_;
  redisContext* ctx_ = nullptr;
  std::chrono::steady_clock::time_point retry_at_{};
  std::chrono::milliseconds backoff_{0};
  bool fresh_ = false;  // connected by this call: a failure now is Redis's, not a stale socket's
};

// Connections for the request threads: one is taken for a request's commands and given back;
// one that failed is closed rather than kept (no backoff carried over to the next request).
class RedisPool {
 public:
  explicit RedisPool(RedisUrl url) : url_(std::move(url)) {}
  class Lease {
   public:
    Lease(RedisPool* pool, std::unique_ptr<RedisConnection> c) : pool_(pool), c_(std::move(c)) {}
    Lease(Lease&&) = default;
    ~Lease() {
      if (c_) pool_->give_back(std::move(c_));
    }
    RedisConnection* operator->() { return c_.get(); }
    RedisConnection& operator*() { return *c_; }

   private:
    RedisPool* pool_;
    std::unique_ptr<RedisConnection> c_;
  };
  Lease take();

  const RedisUrl& url() const { return url_; }

 private:
  void give_back(std::unique_ptr<RedisConnection> c);
  const RedisUrl url_;
  std::mutex mu_;
  std::vector<std::unique_ptr<RedisConnection>> idle_;
};

}  // namespace unfold::service
