// The connection layer under the HTTP API: an httplib::Server whose connections are held by the
// server itself, not by one pool thread each for as long as the client keeps them open.
//
//   accept (httplib's loop) -> admission (connection caps per client address and in all)
//   -> the gate: one poll() thread holds every connection that is waiting for a request, reads
//      its header block without blocking, and enforces the header deadline, size and line count
//   -> a fixed pool of request threads: httplib parses and routes the complete header block and
//      reads the body through ConnectionStream, which enforces a minimum upload rate after a
//      grace period and a write progress timeout
//   -> back to the gate while the connection is kept alive, else closed.
//
// A slow client (slowloris: a header byte every few seconds; or a body trickled) therefore costs
// no thread while its headers arrive, and a request thread for at most the body grace period.
// Only the HTTP edge (this file, http_api.cc, routes/) and main.cc see httplib (never Eigen:
// httplib.h includes <resolv.h>, whose `_res` macro breaks Eigen's headers).
#pragma once

#include <httplib.h>

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "config.h"

namespace unfold::service {


// Counters for /metrics, read at scrape time.
struct ConnectionStats {
  long open = 0;     // connections held
  long waiting = 0;  // held by the gate (idle or receiving headers)
  long busy = 0;     // on a request thread
  std::map<std::string, std::uint64_t> refused;  // by reason
};

class GuardedServer : public httplib::Server {
 public:
  explicit GuardedServer(ConnectionLimits limits);
  ~GuardedServer() override;
  GuardedServer(const GuardedServer&) = delete;
  GuardedServer& operator=(const GuardedServer&) = delete;

  // Serves on the socket bound with bind_to_port / bind_to_any_port until stop() (blocking).
  bool serve();
  // Stops accepting, closes every connection and joins the threads.
  void shutdown();
  // The access logger (called after each response): also notes a `Connection: close` answer,
  // which then closes the connection (httplib itself keeps it open).
  void set_access_logger(httplib::Logger logger);

  ConnectionStats stats() const;
  const ConnectionLimits& limits() const;

  // One connection's bytes in, everything the server answers out, with no socket: requests are
  // parsed and routed exactly as from a client (pipelined ones in turn). For the request-path
  // fuzzer and tests.
  std::string serve_bytes(const std::string& request);

  // For handlers, on the thread serving the request: true once the client has closed its end or
  // the connection broke (a synchronous job then stops).
  static bool client_gone();

  struct Impl;

 private:
  bool process_and_close_socket(socket_t sock) override;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unfold::service
