// The replay driver shared by the fuzz targets' non-libFuzzer builds (tests/gltf/gltf_fuzzer.cc,
// tests/server/request_fuzzer.cc): every file under the given paths is fed to
// LLVMFuzzerTestOneInput, in the variants the target asks for, under the limits the libFuzzer
// binary gets (-rss_limit_mb, -timeout, same flags). A watchdog thread ends the process when the
// resident set passes the limit or one input runs past the timeout; in builds without a
// shadow-memory sanitizer the address space is also capped at the limit above the start-up size
// (RLIMIT_AS, which ASan's terabytes of shadow mappings would break) and a failed allocation
// aborts, so that one huge allocation fails at once instead of being caught. A path that does
// not exist, a file that cannot be read, or no file at all is a failure.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <new>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size);

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define UNFOLD_SHADOW_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define UNFOLD_SHADOW_SANITIZER 1
#endif
#endif

namespace unfold::fuzz {

inline std::atomic<long long> input_started_ms{0};  // 0: between inputs
inline char current_input[4096] = "";
inline const char* replay_name = "fuzz_replay";

inline long long now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Fields of /proc/self/statm in MB: 0 total program size, 1 resident set.
inline long statm_mb(int field) {
  long v[2] = {0, 0};
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &v[0], &v[1]) != 2) v[0] = v[1] = 0;
    std::fclose(f);
  }
  return v[field] * (sysconf(_SC_PAGESIZE) / 1024) / 1024;
}

[[noreturn]] inline void die(const char* what) {
  std::fprintf(stderr, "%s: %s while replaying %s\n", replay_name, what, current_input);
  std::fflush(stderr);
  std::_Exit(1);
}

inline void start_limits(long rss_limit_mb, long timeout_s) {
#ifndef UNFOLD_SHADOW_SANITIZER
  const rlim_t cap = static_cast<rlim_t>(statm_mb(0) + rss_limit_mb) << 20;
  const rlimit as{cap, cap};
  if (setrlimit(RLIMIT_AS, &as) != 0) std::perror("setrlimit(RLIMIT_AS)");
  std::set_new_handler([] { die("out-of-memory (an allocation failed under RLIMIT_AS)"); });
#endif
  std::thread([rss_limit_mb, timeout_s] {
    char what[128];
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const long rss = statm_mb(1);
      if (rss > rss_limit_mb) {
        std::snprintf(what, sizeof what, "out-of-memory (rss %ld MB > %ld MB)", rss, rss_limit_mb);
        die(what);
      }
      const long long started = input_started_ms.load();
      if (started != 0 && now_ms() - started > 1000 * timeout_s) {
        std::snprintf(what, sizeof what, "timeout (one input ran over %ld s)", timeout_s);
        die(what);
      }
    }
  }).detach();
}

// `variants(bytes)`: the inputs one file gives (the whole file, cuts, other framings).
// Returns main()'s exit status.
inline int replay_main(int argc, char** argv, const char* name,
                       const std::function<std::vector<std::string>(const std::string&)>& variants) {
  namespace fs = std::filesystem;
  replay_name = name;
  long rss_limit_mb = 2048, timeout_s = 20;  // as CMake runs the libFuzzer binaries
  std::vector<fs::path> paths;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "-rss_limit_mb=", 14) == 0) {
      rss_limit_mb = std::atol(argv[i] + 14);
    } else if (std::strncmp(argv[i], "-timeout=", 9) == 0) {
      timeout_s = std::atol(argv[i] + 9);
    } else {
      paths.emplace_back(argv[i]);
    }
  }
  start_limits(rss_limit_mb, timeout_s);
  int files = 0, failures = 0;
  long long slowest_ms = 0;
  std::string slowest;
  auto run = [&](const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "%s: cannot read %s\n", name, path.c_str());
      ++failures;
      return;
    }
    std::ostringstream s;
    s << in.rdbuf();
    std::snprintf(current_input, sizeof current_input, "%s", path.c_str());
    for (const std::string& input : variants(s.str())) {
      const long long started = now_ms();
      input_started_ms.store(started);
      LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(input.data()), input.size());
      input_started_ms.store(0);
      if (now_ms() - started > slowest_ms) {
        slowest_ms = now_ms() - started;
        slowest = current_input;
      }
    }
    ++files;
  };
  for (const fs::path& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) run(e.path());
      }
    } else if (fs::is_regular_file(p, ec)) {
      run(p);
    } else {
      std::fprintf(stderr, "%s: %s: no such file or folder\n", name, p.c_str());
      ++failures;
    }
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf(
      "%s: replayed %d files (rss limit %ld MB, timeout %ld s; peak rss %ld MB, slowest input "
      "%.1f s: %s)\n",
      name, files, rss_limit_mb, timeout_s, usage.ru_maxrss / 1024, 1e-3 * slowest_ms,
      slowest.c_str());
  if (files == 0) std::fprintf(stderr, "%s: no input files\n", name);
  return failures == 0 && files > 0 ? 0 : 1;
}

// The whole input and three truncations of it.
inline std::vector<std::string> whole_and_cuts(const std::string& bytes) {
  std::vector<std::string> out{bytes};
  for (std::size_t cut : {bytes.size() / 3, bytes.size() / 2, bytes.size() - bytes.size() / 10}) {
    out.push_back(bytes.substr(0, cut));
  }
  return out;
}

}  // namespace unfold::fuzz
