// The decoder sandbox (decode_sandbox.h): posix_spawn, pipes polled against a deadline, kill and
// reap, every ending mapped to a Status that names the format.
#include "unfold/scene/decode_sandbox.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace unfold::scene {
namespace {

// What the child writes on stderr that this side keeps (the importer's message).
constexpr std::size_t kMaxStderrBytes = 4096;

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string signal_name(int sig) {
  switch (sig) {
    case SIGSEGV:
      return "SIGSEGV";
    case SIGABRT:
      return "SIGABRT";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    case SIGKILL:
      return "SIGKILL";
    case SIGXCPU:
      return "SIGXCPU";
    case SIGXFSZ:
      return "SIGXFSZ";
    case SIGPIPE:
      return "SIGPIPE";
    case SIGTERM:
      return "SIGTERM";
    case SIGSYS:
      return "SIGSYS";
    case SIGTRAP:
      return "SIGTRAP";
    default:
      return "signal " + std::to_string(sig);
  }
}

// The importer's message, one line, printable ASCII, bounded.
std::string clean_message(const std::string& raw) {
  std::string out;
  for (char c : raw) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u == '\n' || u == '\r' || u == '\t') {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else if (u >= 0x20 && u < 0x7f) {
      out += c;
    }
    if (out.size() >= 400) {
      out += "...";
      break;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

bool set_nonblocking(int fd) {
  const int flags = fcntl(fd, F_GETFL);
  return flags >= 0 && fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

struct Pipe {
  int fd[2] = {-1, -1};
  bool open() { return pipe2(fd, O_CLOEXEC) == 0; }
  void close_end(int i) {
    if (fd[i] >= 0) ::close(fd[i]);
    fd[i] = -1;
  }
  ~Pipe() {
    close_end(0);
    close_end(1);
  }
};

// SIGPIPE is held back in the calling thread while it writes to the child (a child that exits
// early must not kill a server that ignores nothing), and a pending one is consumed after.
class SigpipeGuard {
 public:
  SigpipeGuard() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &set, &old_);
  }
  ~SigpipeGuard() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGPIPE);
    const timespec zero{0, 0};
    while (sigtimedwait(&set, nullptr, &zero) == SIGPIPE) {
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }

 private:
  sigset_t old_;
};

}  // namespace

std::string decoder_executable(const DecoderOptions& options) {
  if (!options.decoder_path.empty()) return options.decoder_path;
  std::vector<char> buf(4096);
  const ssize_t n = readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n <= 0) return "unfold-decode";
  std::string self(buf.data(), static_cast<std::size_t>(n));
  const std::size_t slash = self.rfind('/');
  return (slash == std::string::npos ? std::string(".") : self.substr(0, slash)) + "/unfold-decode";
}

StatusOr<Scene> decode_in_sandbox(const std::string& bytes, const std::string& format,
                                  const DecoderOptions& options, DecodeReport* report) {
  const std::string who = "the " + upper(format) + " decoder";
  for (char c : format) {
    if (!std::isalnum(static_cast<unsigned char>(c))) {
      return InvalidArgument("decoder format '" + format + "': letters and digits only");
    }
  }
  if (format.empty() || format.size() > 16)
    return InvalidArgument("decoder format: 1 to 16 characters");
  const std::string exe = decoder_executable(options);
  if (access(exe.c_str(), X_OK) != 0) {
    return IoError(who + " is not available: '" + exe + "' is not an executable (" +
                   std::strerror(errno) + ")");
  }

  Pipe in, out, err;
  if (!in.open() || !out.open() || !err.open()) return IoError(who + ": cannot create pipes");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in.fd[0], 0);
  posix_spawn_file_actions_adddup2(&actions, out.fd[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err.fd[1], 2);
  // Everything else the server holds (sockets, files without O_CLOEXEC) stays out of the child;
  // the child closes any descriptor above 2 once more itself.
  posix_spawn_file_actions_addclosefrom_np(&actions, 3);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

  const std::string as = std::to_string(options.max_address_space);
  const std::string cpu = std::to_string(std::max(1, options.max_cpu_seconds));
  std::vector<std::string> args = {exe, format, "--address-space", as, "--cpu-seconds", cpu};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The child's environment is empty but for the test hook (read by unfold-decode itself; only
  // whoever starts this process sets its environment, never a client).
  std::vector<std::string> env_strings;
  if (const char* fault = std::getenv("UNFOLD_DECODE_TEST_FAULT")) {
    env_strings.push_back(std::string("UNFOLD_DECODE_TEST_FAULT=") + fault);
  }
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);

  const auto start = std::chrono::steady_clock::now();
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, exe.c_str(), &actions, &attr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (spawned != 0) {
    return IoError(who + " could not be started: " + std::strerror(spawned));
  }
  in.close_end(0);
  out.close_end(1);
  err.close_end(1);
  set_nonblocking(in.fd[1]);
  set_nonblocking(out.fd[0]);
  set_nonblocking(err.fd[0]);

  std::string message, errors;
  std::size_t written = 0;
  bool timed_out = false, too_much = false;
  {
    SigpipeGuard guard;
    if (bytes.empty()) in.close_end(1);
    std::vector<char> buf(1 << 16);
    while (out.fd[0] >= 0 || err.fd[0] >= 0) {
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (elapsed >= options.timeout_seconds) {
        timed_out = true;
        break;
      }
      pollfd fds[3];
      int nfds = 0;
      int idx_in = -1, idx_out = -1, idx_err = -1;
      if (in.fd[1] >= 0) idx_in = nfds, fds[nfds++] = {in.fd[1], POLLOUT, 0};
      if (out.fd[0] >= 0) idx_out = nfds, fds[nfds++] = {out.fd[0], POLLIN, 0};
      if (err.fd[0] >= 0) idx_err = nfds, fds[nfds++] = {err.fd[0], POLLIN, 0};
      const int wait_ms = static_cast<int>(
          std::min(1000.0, std::max(1.0, (options.timeout_seconds - elapsed) * 1000)));
      const int ready = poll(fds, static_cast<nfds_t>(nfds), wait_ms);
      if (ready < 0) {
        if (errno == EINTR) continue;
        break;
      }
      if (idx_in >= 0 && fds[idx_in].revents) {
        if (fds[idx_in].revents & (POLLERR | POLLHUP)) {
          in.close_end(1);  // the child stopped reading: its exit status says why
        } else {
          const ssize_t n = write(in.fd[1], bytes.data() + written,
                                  std::min<std::size_t>(bytes.size() - written, 1 << 16));
          if (n > 0) written += static_cast<std::size_t>(n);
          if ((n < 0 && errno != EAGAIN && errno != EINTR) || written == bytes.size()) {
            in.close_end(1);
          }
        }
      }
      if (idx_out >= 0 && fds[idx_out].revents) {
        const ssize_t n = read(out.fd[0], buf.data(), buf.size());
        if (n > 0) {
          message.append(buf.data(), static_cast<std::size_t>(n));
          if (message.size() > options.max_output_bytes ||
              message.size() > options.limits.max_message_bytes) {
            too_much = true;
            break;
          }
        } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
          out.close_end(0);
        }
      }
      if (idx_err >= 0 && fds[idx_err].revents) {
        const ssize_t n = read(err.fd[0], buf.data(), buf.size());
        if (n > 0) {
          if (errors.size() < kMaxStderrBytes) {
            errors.append(buf.data(), std::min<std::size_t>(static_cast<std::size_t>(n),
                                                            kMaxStderrBytes - errors.size()));
          }
        } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
          err.close_end(0);
        }
      }
    }
    in.close_end(1);
  }
  if (timed_out || too_much) kill(pid, SIGKILL);
  int wstatus = 0;
  // Reap the child; one that closed its pipes and went on running is killed at the deadline.
  while (true) {
    const pid_t r = waitpid(pid, &wstatus, WNOHANG);
    if (r == pid || (r < 0 && errno != EINTR)) break;
    if (r == 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
                      options.timeout_seconds) {
      timed_out = true;
      kill(pid, SIGKILL);
      while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
      }
      break;
    }
    if (r == 0) usleep(2000);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (report != nullptr) {
    report->seconds = seconds;
    report->message_bytes = message.size();
  }
  char limit_text[64];
  if (timed_out) {
    std::snprintf(limit_text, sizeof limit_text, "%g", options.timeout_seconds);
    return InvalidMesh(who + " failed: timed out after " + limit_text + " s");
  }
  if (too_much) {
    return InvalidMesh(
        who + " failed: it wrote more than " +
        std::to_string(std::min(options.max_output_bytes, options.limits.max_message_bytes)) +
        " bytes");
  }
  const std::string said = clean_message(errors);
  if (WIFSIGNALED(wstatus)) {
    const int sig = WTERMSIG(wstatus);
    if (sig == SIGXCPU || (sig == SIGKILL && seconds < options.timeout_seconds)) {
      // RLIMIT_CPU: SIGXCPU at the soft limit, SIGKILL at the hard one.
      return InvalidMesh(who + " failed: exceeded its CPU time limit of " +
                         std::to_string(options.max_cpu_seconds) + " s (killed by " +
                         signal_name(sig) + ")");
    }
    return InvalidMesh(who + " failed: killed by signal " + std::to_string(sig) + " (" +
                       signal_name(sig) + ")");
  }
  const int code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
  switch (code) {
    case kDecoderOk:
      break;
    case kDecoderImportFailed:
      return InvalidMesh(who +
                         " could not read the file: " + (said.empty() ? "no reason given" : said));
    case kDecoderOutOfMemory:
      return InvalidMesh(who + " failed: exceeded its memory limit of " +
                         std::to_string(options.max_address_space >> 20) + " MiB");
    case kDecoderRefused:
      return InvalidMesh(who + " refused the file: " + (said.empty() ? "over the limits" : said));
    default:
      return InvalidMesh(who + " failed: exit status " + std::to_string(code) +
                         (said.empty() ? std::string() : ": " + said));
  }
  uint32_t flags = 0;
  StatusOr<Scene> scene = decode_scene_message(message, options.limits, &flags);
  if (!scene.ok()) {
    return InvalidMesh(who + " wrote an invalid scene: " + scene.status().message());
  }
  if (report != nullptr) report->network_isolated = (flags & kSceneFlagNetworkIsolated) != 0;
  return scene;
}

}  // namespace unfold::scene
