#include "http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

namespace unfold::service {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t, Clock::time_point now) {
  return std::chrono::duration<double>(now - t).count();
}

// One client connection, owned by the gate while it waits for a request and by one request
// thread while a request is served.
struct Connection {
  int fd = -1;
  std::string peer_ip;
  int peer_port = 0;
  // Bytes read from the socket and not yet consumed by httplib: buf[pos..].
  std::string buf;
  std::size_t pos = 0;
  Clock::time_point waiting_since;  // entered the gate
  Clock::time_point first_byte;     // of the request whose header block is arriving
  bool has_first_byte = false;
  bool check_now = false;  // look at the buffer before waiting (new, or back with bytes)
  int requests = 0;
  // The request being served.
  Clock::time_point request_start;
  std::size_t request_bytes = 0;
  bool close_after = false;  // the response said Connection: close
  // Lingering close: the answer is out and our side shut; what the client still sends is read
  // and dropped until it closes or this time, so that its last request's answer is not lost to a
  // reset (closing a socket with unread bytes resets the connection).
  bool closing = false;
  Clock::time_point closing_until;
  bool broken = false;       // a read or write failed, timed out or was too slow

  std::size_t buffered() const { return buf.size() - pos; }
  void consume(std::size_t n) {
    pos += n;
    if (pos == buf.size()) {
      buf.clear();
      pos = 0;
    }
  }
};

thread_local Connection* t_connection = nullptr;

// httplib reads and writes the request through this: bytes the gate already read come first,
// then the socket, with the upload-rate and progress limits; writes never block past the
// progress timeout.
class ConnectionStream : public httplib::Stream {
 public:
  ConnectionStream(Connection& c, const ConnectionLimits& limits, const std::atomic<bool>& stopping,
                   std::atomic<std::uint64_t>& slow_bodies)
      : c_(c), limits_(limits), stopping_(stopping), slow_bodies_(slow_bodies) {}

  bool is_readable() const override { return c_.buffered() > 0 || wait_for(POLLIN); }
  bool is_writable() const override { return wait_for(POLLOUT); }

  ssize_t read(char* ptr, size_t size) override {
    if (size == 0) return 0;
    if (c_.buffered() > 0) {
      const std::size_t n = std::min(size, c_.buffered());
      std::memcpy(ptr, c_.buf.data() + c_.pos, n);
      c_.consume(n);
      c_.request_bytes += n;
      return static_cast<ssize_t>(n);
    }
    for (;;) {
      if (!wait_for(POLLIN)) return -1;
      const ssize_t n = ::recv(c_.fd, ptr, size, MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) continue;
      if (n <= 0) {
        c_.broken = true;
      } else {
        c_.request_bytes += static_cast<std::size_t>(n);
      }
      return n;
    }
  }

  ssize_t write(const char* ptr, size_t size) override {
    std::size_t done = 0;
    while (done < size) {
      if (!wait_for(POLLOUT)) return done > 0 ? static_cast<ssize_t>(done) : -1;
      const ssize_t n = ::send(c_.fd, ptr + done, size - done, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) continue;
      if (n <= 0) {
        c_.broken = true;
        return done > 0 ? static_cast<ssize_t>(done) : -1;
      }
      done += static_cast<std::size_t>(n);
    }
    return static_cast<ssize_t>(done);
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = c_.peer_ip;
    port = c_.peer_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    ip.clear();
    port = 0;
    if (::getsockname(c_.fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (addr.ss_family == AF_INET) {
      const auto* a = reinterpret_cast<const sockaddr_in*>(&addr);
      ::inet_ntop(AF_INET, &a->sin_addr, text, sizeof text);
      port = ntohs(a->sin_port);
    } else if (addr.ss_family == AF_INET6) {
      const auto* a = reinterpret_cast<const sockaddr_in6*>(&addr);
      ::inet_ntop(AF_INET6, &a->sin6_addr, text, sizeof text);
      port = ntohs(a->sin6_port);
    }
    ip = text;
  }
  socket_t socket() const override { return c_.fd; }

 private:
  // Waits in short slices until the socket is ready for `events`. False when the connection
  // made no progress for io_timeout_s, the server stops, or (reading) the upload has fallen
  // below the minimum rate after the grace period: that request then fails and its connection
  // ends, freeing this thread.
  bool wait_for(short events) const {
    const Clock::time_point start = Clock::now();
    for (;;) {
      const Clock::time_point now = Clock::now();
      if (stopping_) return false;
      if (seconds_since(start, now) > limits_.io_timeout_s) {
        c_.broken = true;
        return false;
      }
      if (events == POLLIN) {
        const double elapsed = seconds_since(c_.request_start, now);
        if (elapsed > limits_.body_grace_s &&
            static_cast<double>(c_.request_bytes) < limits_.min_upload_kib_s * 1024.0 * elapsed) {
          c_.broken = true;
          ++slow_bodies_;
          return false;
        }
      }
      pollfd p{c_.fd, events, 0};
      const int r = ::poll(&p, 1, 100);
      if (r > 0) {
        if (p.revents & events) return true;
        // Hang-up or error: a read then sees it (0 or -1); a write cannot go on.
        if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) return events == POLLIN;
      }
      if (r < 0 && errno != EINTR) return false;
    }
  }

  Connection& c_;
  const ConnectionLimits& limits_;
  const std::atomic<bool>& stopping_;
  std::atomic<std::uint64_t>& slow_bodies_;
};

// A connection held in memory (serve_bytes): reads from a string, writes to another.
class MemoryStream : public httplib::Stream {
 public:
  explicit MemoryStream(const std::string& in) : in_(in) {}
  bool is_readable() const override { return pos_ < in_.size(); }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, in_.size() - pos_);
    std::memcpy(ptr, in_.data() + pos_, n);
    pos_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    out_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 1;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 2;
  }
  socket_t socket() const override { return INVALID_SOCKET; }
  bool consumed() const { return pos_ >= in_.size(); }
  std::string take_output() { return std::move(out_); }

 private:
  const std::string& in_;
  std::size_t pos_ = 0;
  std::string out_;
};

// Accepting happens on httplib's own loop; it hands each socket to process_and_close_socket,
// which returns at once (the gate takes the connection from there).
class InlineQueue : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override {}
};

std::string problem_response(int status, const char* reason, const char* slug,
                             const std::string& detail, const char* extra_headers = "") {
  const std::string body = std::string("{\"type\":\"https://unfold.dev/problems/") + slug +
                           "\",\"title\":\"" + reason + "\",\"status\":" +
                           std::to_string(status) + ",\"detail\":\"" + detail + "\"}";
  return "HTTP/1.1 " + std::to_string(status) + " " + reason +
         "\r\nContent-Type: application/problem+json\r\nConnection: close\r\n" + extra_headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

// The end of a header block in buf[from..], or npos: a blank line (CRLF CRLF, or LF LF).
std::size_t header_end(const std::string& buf, std::size_t from) {
  const std::size_t crlf = buf.find("\r\n\r\n", from);
  const std::size_t lf = buf.find("\n\n", from);
  if (crlf == std::string::npos) return lf == std::string::npos ? lf : lf + 2;
  if (lf == std::string::npos || crlf + 2 < lf) return crlf + 4;
  return lf + 2;
}

}  // namespace

struct GuardedServer::Impl {
  GuardedServer* server;
  ConnectionLimits limits;
  std::atomic<bool> stopping{false};
  int wake_fd = -1;

  mutable std::mutex mu;  // everything below
  std::map<std::string, long> per_client;
  long open = 0;
  long busy = 0;
  std::vector<std::unique_ptr<Connection>> incoming;  // for the gate: new and kept-alive
  std::deque<std::unique_ptr<Connection>> ready;      // complete header blocks, for the threads
  std::condition_variable ready_cv;
  std::map<std::string, std::uint64_t> refused;
  long waiting = 0;

  std::atomic<std::uint64_t> slow_bodies{0};
  std::thread gate;
  std::vector<std::thread> threads;
  bool started = false;
  // serve() and shutdown() can race (a SIGTERM right after start): serve() says it is entering
  // httplib's loop before it looks at `stopping`, shutdown() sets `stopping` before it looks at
  // `serving`, so one of them always sees the other.
  std::atomic<bool> serving{false};
  std::atomic<bool> served{false};

  Impl(GuardedServer* s, ConnectionLimits l) : server(s), limits(l) {
    wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  }
  ~Impl() {
    if (wake_fd >= 0) ::close(wake_fd);
  }

  void wake() const {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd, &one, sizeof one);
  }

  void count_refused(const std::string& reason) {
    std::lock_guard<std::mutex> lock(mu);
    ++refused[reason];
  }

  // Ends a connection this process holds (counted in `open`).
  void close_connection(std::unique_ptr<Connection> c) {
    ::shutdown(c->fd, SHUT_RDWR);
    ::close(c->fd);
    std::lock_guard<std::mutex> lock(mu);
    --open;
    auto it = per_client.find(c->peer_ip);
    if (it != per_client.end() && --it->second <= 0) per_client.erase(it);
  }

  // Best effort: the canned answer goes out if the socket takes it at once, then the
  // connection lingers closed.
  void refuse(std::unique_ptr<Connection> c, const std::string& response) {
    [[maybe_unused]] const ssize_t n =
        ::send(c->fd, response.data(), response.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    linger(std::move(c));
  }

  // Our side shut, the connection stays with the gate until the client closes its side (or 2 s).
  void linger(std::unique_ptr<Connection> c) {
    ::shutdown(c->fd, SHUT_WR);
    c->closing = true;
    c->closing_until = Clock::now() + std::chrono::seconds(2);
    c->buf.clear();
    c->pos = 0;
    {
      std::lock_guard<std::mutex> lock(mu);
      incoming.push_back(std::move(c));
    }
    wake();
  }

  // Drops what a lingering connection sends; true when it is done (closed by the client, or
  // its time is up).
  bool drain_closing(Connection& c, bool readable, Clock::time_point now) {
    if (now > c.closing_until) return true;
    if (!readable) return false;
    char sink[16384];
    for (int i = 0; i < 4; ++i) {
      const ssize_t n = ::recv(c.fd, sink, sizeof sink, MSG_DONTWAIT);
      if (n == 0) return true;
      if (n < 0) return !(errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR);
    }
    return false;
  }

  void adopt(socket_t sock) {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    auto c = std::make_unique<Connection>();
    c->fd = sock;
    if (::getpeername(sock, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
      char text[INET6_ADDRSTRLEN] = {};
      if (addr.ss_family == AF_INET) {
        const auto* a = reinterpret_cast<const sockaddr_in*>(&addr);
        ::inet_ntop(AF_INET, &a->sin_addr, text, sizeof text);
        c->peer_port = ntohs(a->sin_port);
      } else if (addr.ss_family == AF_INET6) {
        const auto* a = reinterpret_cast<const sockaddr_in6*>(&addr);
        ::inet_ntop(AF_INET6, &a->sin6_addr, text, sizeof text);
        c->peer_port = ntohs(a->sin6_port);
      }
      c->peer_ip = text;
    }
    std::string refusal;
    {
      std::lock_guard<std::mutex> lock(mu);
      if (stopping) {
        refusal = problem_response(503, "Service unavailable", "shutting-down",
                                   "the server is shutting down");
        ++refused["shutting_down"];
      } else if (open >= limits.max_connections) {
        refusal = problem_response(503, "Service unavailable", "too-many-connections",
                                   "the server holds its maximum number of connections",
                                   "Retry-After: 1\r\n");
        ++refused["max_connections"];
      } else if (per_client[c->peer_ip] >= limits.max_connections_per_client) {
        refusal = problem_response(429, "Too many requests", "too-many-connections",
                                   "this client address holds its maximum number of connections",
                                   "Retry-After: 1\r\n");
        ++refused["max_connections_per_client"];
      }
      if (refusal.empty()) {
        ++open;
        ++per_client[c->peer_ip];
      }
    }
    if (!refusal.empty()) {
      [[maybe_unused]] const ssize_t n =
          ::send(sock, refusal.data(), refusal.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      ::shutdown(sock, SHUT_RDWR);
      ::close(sock);
      return;
    }
    const int one = 1;
    ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    to_gate(std::move(c));
  }

  void to_gate(std::unique_ptr<Connection> c) {
    c->waiting_since = Clock::now();
    c->has_first_byte = c->buffered() > 0;
    c->check_now = c->has_first_byte;
    if (c->has_first_byte) c->first_byte = c->waiting_since;
    {
      std::lock_guard<std::mutex> lock(mu);
      incoming.push_back(std::move(c));
    }
    wake();
  }

  enum class Read { kPartial, kComplete, kClosed, kTooLarge, kTooManyLines };

  // Reads what the socket has (without blocking, at most up to the header limit) and says
  // whether a complete header block is now buffered.
  Read read_headers(Connection& c) {
    char chunk[4096];
    for (;;) {
      const std::size_t end = header_end(c.buf, c.pos);
      if (end != std::string::npos) {
        const long lines = std::count(c.buf.begin() + static_cast<long>(c.pos),
                                      c.buf.begin() + static_cast<long>(end), '\n');
        // The request line, the fields, the blank line.
        if (lines > limits.max_header_lines + 2) return Read::kTooManyLines;
        if (end - c.pos > limits.max_header_bytes) return Read::kTooLarge;
        return Read::kComplete;
      }
      if (c.buffered() >= limits.max_header_bytes) return Read::kTooLarge;
      const std::size_t want = std::min(sizeof chunk, limits.max_header_bytes + 4 - c.buffered());
      const ssize_t n = ::recv(c.fd, chunk, want, MSG_DONTWAIT);
      if (n == 0) return Read::kClosed;
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return Read::kPartial;
        return Read::kClosed;
      }
      if (!c.has_first_byte) {
        c.has_first_byte = true;
        c.first_byte = Clock::now();
      }
      c.buf.append(chunk, static_cast<std::size_t>(n));
    }
  }

  void gate_loop() {
    std::vector<std::unique_ptr<Connection>> held;
    std::vector<pollfd> fds;
    while (!stopping) {
      {
        std::lock_guard<std::mutex> lock(mu);
        for (auto& c : incoming) held.push_back(std::move(c));
        incoming.clear();
        waiting = static_cast<long>(held.size());
      }
      fds.assign(1, pollfd{wake_fd, POLLIN, 0});
      for (const auto& c : held) fds.push_back(pollfd{c->fd, POLLIN, 0});
      // A connection back with a pipelined request buffered is looked at without waiting.
      const bool now_due = std::any_of(held.begin(), held.end(),
                                       [](const auto& c) { return c->check_now; });
      const int r = ::poll(fds.data(), fds.size(), now_due ? 0 : 100);
      if (stopping) break;
      if (r < 0 && errno != EINTR) continue;
      if (fds[0].revents & POLLIN) {
        std::uint64_t count;
        while (::read(wake_fd, &count, sizeof count) > 0) {
        }
      }
      const Clock::time_point now = Clock::now();
      std::vector<std::unique_ptr<Connection>> keep;
      keep.reserve(held.size());
      for (std::size_t i = 0; i < held.size(); ++i) {
        std::unique_ptr<Connection>& c = held[i];
        const short revents = fds[i + 1].revents;
        if (c->closing) {
          if (drain_closing(*c, revents != 0, now)) {
            close_connection(std::move(c));
          } else {
            keep.push_back(std::move(c));
          }
          continue;
        }
        Read state = Read::kPartial;
        if (revents != 0 || c->check_now) state = read_headers(*c);
        c->check_now = false;
        switch (state) {
          case Read::kComplete:
            dispatch(std::move(c));
            continue;
          case Read::kClosed:
            close_connection(std::move(c));
            continue;
          case Read::kTooLarge:
            count_refused("header_too_large");
            refuse(std::move(c),
                   problem_response(431, "Request header fields too large", "headers-too-large",
                                    "the request line and headers exceed " +
                                        std::to_string(limits.max_header_bytes) + " bytes"));
            continue;
          case Read::kTooManyLines:
            count_refused("header_too_many");
            refuse(std::move(c),
                   problem_response(431, "Request header fields too large", "headers-too-many",
                                    "the request has more than " +
                                        std::to_string(limits.max_header_lines) + " header fields"));
            continue;
          case Read::kPartial:
            break;
        }
        if (c->has_first_byte && seconds_since(c->first_byte, now) > limits.header_timeout_s) {
          count_refused("header_timeout");
          refuse(std::move(c),
                 problem_response(408, "Request timeout", "header-timeout",
                                  "the request headers did not arrive within " +
                                      std::to_string(static_cast<int>(limits.header_timeout_s)) +
                                      " s"));
          continue;
        }
        if (!c->has_first_byte && seconds_since(c->waiting_since, now) > limits.keep_alive_s) {
          close_connection(std::move(c));
          continue;
        }
        keep.push_back(std::move(c));
      }
      held.swap(keep);
    }
    for (auto& c : held) close_connection(std::move(c));
    std::lock_guard<std::mutex> lock(mu);
    for (auto& c : incoming) {
      ::shutdown(c->fd, SHUT_RDWR);
      ::close(c->fd);
      --open;
    }
    incoming.clear();
    waiting = 0;
  }

  void dispatch(std::unique_ptr<Connection> c) {
    {
      std::lock_guard<std::mutex> lock(mu);
      ready.push_back(std::move(c));
    }
    ready_cv.notify_one();
  }

  void request_loop() {
    for (;;) {
      std::unique_ptr<Connection> c;
      {
        std::unique_lock<std::mutex> lock(mu);
        ready_cv.wait(lock, [&] { return stopping || !ready.empty(); });
        if (ready.empty()) return;
        c = std::move(ready.front());
        ready.pop_front();
        ++busy;
      }
      const bool keep = serve_one(*c);
      {
        std::lock_guard<std::mutex> lock(mu);
        --busy;
      }
      if (keep) {
        to_gate(std::move(c));
      } else if (c->broken || stopping) {
        close_connection(std::move(c));
      } else {
        linger(std::move(c));  // answered, with Connection: close
      }
    }
  }

  // One request of `c`, whose header block is buffered. True when the connection stays open.
  bool serve_one(Connection& c) {
    c.request_start = Clock::now();
    c.request_bytes = 0;
    c.close_after = false;
    const bool last = c.requests + 1 >= limits.max_requests_per_connection || stopping;
    ConnectionStream stream(c, limits, stopping, slow_bodies);
    bool connection_closed = false;
    t_connection = &c;
    bool ok = false;
    try {
      ok = server->process_request(stream, last, connection_closed, nullptr);
    } catch (...) {
      ok = false;
    }
    t_connection = nullptr;
    ++c.requests;
    return ok && !connection_closed && !last && !c.close_after && !c.broken && !stopping;
  }
};

GuardedServer::GuardedServer(ConnectionLimits limits)
    : impl_(std::make_unique<Impl>(this, limits)) {
  new_task_queue = [] { return new InlineQueue; };
}

GuardedServer::~GuardedServer() { shutdown(); }

bool GuardedServer::process_and_close_socket(socket_t sock) {
  impl_->adopt(sock);
  return true;
}

bool GuardedServer::serve() {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    if (!impl_->started) {
      impl_->started = true;
      impl_->gate = std::thread([this] { impl_->gate_loop(); });
      for (int i = 0; i < std::max(1, impl_->limits.threads); ++i) {
        impl_->threads.emplace_back([this] { impl_->request_loop(); });
      }
    }
  }
  // httplib 0.11.4 listens with a backlog of 5: past 5 handshakes waiting for accept(), Linux
  // drops the client's final ACK and the connection completes only on a retransmission (1 s and
  // more). Listening again on the bound socket raises the backlog to the system's maximum.
  if (svr_sock_ != INVALID_SOCKET) ::listen(svr_sock_, SOMAXCONN);
  impl_->serving = true;
  bool ok = false;
  if (!impl_->stopping) ok = listen_after_bind();
  impl_->served = true;
  return ok;
}

void GuardedServer::shutdown() {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stopping = true;
  }
  // httplib's stop() only acts once its loop runs: wait for serve() to get there or give up.
  bool stopped = false;
  while (impl_->serving && !impl_->served) {
    if (!stopped && is_running()) {
      stop();
      stopped = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  impl_->ready_cv.notify_all();
  impl_->wake();
  if (impl_->gate.joinable()) impl_->gate.join();
  for (auto& t : impl_->threads) t.join();
  impl_->threads.clear();
  std::lock_guard<std::mutex> lock(impl_->mu);
  for (auto& c : impl_->ready) {
    ::shutdown(c->fd, SHUT_RDWR);
    ::close(c->fd);
  }
  impl_->ready.clear();
}

void GuardedServer::set_access_logger(httplib::Logger logger) {
  set_logger([logger = std::move(logger)](const httplib::Request& req,
                                           const httplib::Response& res) {
    if (t_connection != nullptr && res.get_header_value("Connection") == "close") {
      t_connection->close_after = true;
    }
    if (logger) logger(req, res);
  });
}

ConnectionStats GuardedServer::stats() const {
  ConnectionStats s;
  std::lock_guard<std::mutex> lock(impl_->mu);
  s.open = impl_->open;
  s.waiting = impl_->waiting;
  s.busy = impl_->busy;
  s.refused = impl_->refused;
  if (const std::uint64_t slow = impl_->slow_bodies.load()) s.refused["slow_body"] = slow;
  return s;
}

const ConnectionLimits& GuardedServer::limits() const { return impl_->limits; }

std::string GuardedServer::serve_bytes(const std::string& request) {
  MemoryStream stream(request);
  for (int i = 0; i < impl_->limits.max_requests_per_connection && !stream.consumed(); ++i) {
    bool connection_closed = false;
    if (!process_request(stream, false, connection_closed, nullptr) || connection_closed) break;
  }
  return stream.take_output();
}

bool GuardedServer::client_gone() {
  Connection* c = t_connection;
  if (c == nullptr) return false;
  if (c->broken) return true;
  pollfd p{c->fd, POLLRDHUP, 0};
  return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR | POLLNVAL)) != 0;
}

}  // namespace unfold::service
