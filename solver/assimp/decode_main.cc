// unfold-decode FORMAT [--address-space BYTES] [--cpu-seconds S]
// unfold-decode --list-extensions
//
// The decoder child of the sandbox (unfold/scene/decode_sandbox.h): reads one file from stdin,
// imports it with assimp (FORMAT, its extension without the dot, is the importer's hint) and
// writes the neutral scene message (unfold/scene/scene_message.h) to stdout; on failure a
// message on stderr and an exit code of DecoderExit. Before it reads a byte it closes every
// descriptor above 2, tries to enter a network namespace of its own (recorded in the message's
// flags), and limits itself: address space and CPU time (from the arguments), open files (no
// new descriptor at all), file size 0 (no file written), no core dumps.
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "unfold/assimp/assimp_import.h"
#include "unfold/scene/decode_sandbox.h"
#include "unfold/scene/scene_message.h"

#if defined(__SANITIZE_ADDRESS__)
#define UNFOLD_DECODE_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UNFOLD_DECODE_ASAN 1
#endif
#endif

#ifdef UNFOLD_DECODE_ASAN
// LeakSanitizer's exit-time scan opens /proc files, which RLIMIT_NOFILE 3 forbids here (the
// process ends right after writing its answer; leaks do not outlive it). A SIGSEGV kills the
// child as in a Release build (the parent names the signal) instead of becoming ASan's exit 1;
// ASan's own findings (overflows, use after free) still end it with their report on stderr.
extern "C" const char* __asan_default_options() { return "detect_leaks=0:handle_segv=0"; }
#endif

namespace {

using unfold::scene::DecoderExit;

int fail(int code, const char* message) {
  std::fprintf(stderr, "%s\n", message);
  return code;
}
int fail(int code, const std::string& message) { return fail(code, message.c_str()); }

bool set_limit(int resource, rlim_t soft, rlim_t hard) {
  const rlimit r{soft, hard};
  return setrlimit(resource, &r) == 0;
}

// The test hook. UNFOLD_DECODE_TEST_FAULT=abort|segv|alloc|hang makes this process fail that
// way on every input; =marker makes it fail the way an input's first line
// "unfold-decode-test-fault: NAME" says (so one server can be made to fail one job and not the
// next). Only the environment of whoever starts the server (or the CLI) sets it: the sandbox
// passes this one variable through and a client can never reach it.
void test_fault(const std::string& input, [[maybe_unused]] unsigned long long address_space) {
  const char* env = std::getenv("UNFOLD_DECODE_TEST_FAULT");
  if (env == nullptr || *env == '\0') return;
  std::string fault = env;
  if (fault == "marker") {
    const std::string tag = "unfold-decode-test-fault: ";
    if (input.compare(0, tag.size(), tag) != 0) return;
    const std::size_t end = input.find_first_of("\r\n", tag.size());
    fault =
        input.substr(tag.size(), end == std::string::npos ? std::string::npos : end - tag.size());
  }
  if (fault == "abort") std::abort();
  if (fault == "segv") raise(SIGSEGV);
  if (fault == "hang") {
    while (true) std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  if (fault == "alloc") {
    // Without bound, touching every page (the address-space limit stops it with bad_alloc).
    std::vector<char*> blocks;
    std::size_t total = 0;
    while (true) {
#ifdef UNFOLD_DECODE_ASAN
      // A sanitizer build runs without RLIMIT_AS (see run()): the hook stops itself at the
      // limit instead, as bad_alloc would, so that sanitizer test runs cannot exhaust the host.
      if (total + (64 << 20) > address_space) throw std::bad_alloc();
#endif
      char* p = new char[64 << 20];
      std::memset(p, 1, 64 << 20);
      blocks.push_back(p);
      total += 64 << 20;
    }
  }
}

int run(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--list-extensions") {
    std::fputs(unfold::assimp::extension_list().c_str(), stdout);
    return DecoderExit::kDecoderOk;
  }
  if (argc < 2)
    return fail(DecoderExit::kDecoderUsage,
                "usage: unfold-decode FORMAT [--address-space BYTES] [--cpu-seconds S]");
  const std::string format = argv[1];
  unsigned long long address_space = 2ull << 30, cpu_seconds = 60;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    char* end = nullptr;
    const unsigned long long v = std::strtoull(argv[i + 1], &end, 10);
    if (end == argv[i + 1] || *end != '\0')
      return fail(DecoderExit::kDecoderUsage, "bad value for " + key);
    if (key == "--address-space") {
      address_space = v;
    } else if (key == "--cpu-seconds") {
      cpu_seconds = v;
    } else {
      return fail(DecoderExit::kDecoderUsage, "unknown option " + key);
    }
  }

  // No descriptor but stdin, stdout, stderr (the parent's posix_spawn closed them already).
  syscall(SYS_close_range, 3u, ~0u, 0u);
  // A network namespace of our own: with no interface but a down loopback, nothing is reachable.
  // Unprivileged, it needs a user namespace too; either may be refused (containers, sysctls).
  uint32_t flags = 0;
  if (unshare(CLONE_NEWNET) == 0 || unshare(CLONE_NEWUSER | CLONE_NEWNET) == 0) {
    flags |= unfold::scene::kSceneFlagNetworkIsolated;
  }
  bool limited = set_limit(RLIMIT_CPU, cpu_seconds, cpu_seconds + 1) &&
                 set_limit(RLIMIT_FSIZE, 0, 0) && set_limit(RLIMIT_CORE, 0, 0) &&
                 set_limit(RLIMIT_NOFILE, 3, 3);  // fds 0-2 only: no open() succeeds
#ifndef UNFOLD_DECODE_ASAN
  // AddressSanitizer reserves terabytes of shadow memory: a sanitizer build cannot run under an
  // address-space limit (its tests of the memory limit are skipped).
  limited = limited && set_limit(RLIMIT_AS, address_space, address_space);
#endif
  if (!limited)
    return fail(DecoderExit::kDecoderSetupFailed,
                std::string("setrlimit: ") + std::strerror(errno));

  std::string input;
  std::vector<char> buf(1 << 16);
  while (true) {
    const ssize_t n = read(0, buf.data(), buf.size());
    if (n > 0) {
      input.append(buf.data(), static_cast<std::size_t>(n));
    } else if (n == 0) {
      break;
    } else if (errno != EINTR) {
      return fail(DecoderExit::kDecoderSetupFailed, "cannot read stdin");
    }
  }
  test_fault(input, address_space);
  if (input.empty()) return fail(DecoderExit::kDecoderImportFailed, "the file is empty");

  unfold::StatusOr<unfold::scene::Scene> scene = unfold::assimp::import_scene(input, format);
  input.clear();
  input.shrink_to_fit();
  if (!scene.ok()) {
    const std::string why = scene.status().message();
    if (why.find("bad_alloc") != std::string::npos)
      return fail(DecoderExit::kDecoderOutOfMemory, why);
    return fail(DecoderExit::kDecoderImportFailed, why);
  }
  if (unfold::Status s = unfold::scene::validate_scene(*scene); !s.ok()) {
    return fail(DecoderExit::kDecoderRefused, s.message());
  }
  const std::string message = unfold::scene::encode_scene_message(*scene, flags);
  std::size_t written = 0;
  while (written < message.size()) {
    const ssize_t n = write(1, message.data() + written, message.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail(DecoderExit::kDecoderSetupFailed, "cannot write stdout");
    written += static_cast<std::size_t>(n);
  }
  return DecoderExit::kDecoderOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::bad_alloc&) {
    return fail(DecoderExit::kDecoderOutOfMemory, "out of memory");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "the importer threw: %s\n", e.what());
    return DecoderExit::kDecoderImportFailed;
  } catch (...) {
    return fail(DecoderExit::kDecoderImportFailed, "the importer threw an unknown exception");
  }
}
