// UNFOLD_TRACE=1 in the environment prints the solver's phases and their timings to stderr
// (a developer aid: nothing in the results depends on it).
#pragma once

#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace unfold::internal {

inline bool trace_enabled() {
  static const bool on = [] {
    const char* v = std::getenv("UNFOLD_TRACE");
    return v != nullptr && v[0] == '1';
  }();
  return on;
}

// Prints "what" and the milliseconds of its scope when tracing is on.
class TraceTimer {
 public:
  explicit TraceTimer(const char* what) : what_(what) {}
  ~TraceTimer() {
    if (trace_enabled())
      std::fprintf(stderr, "[unfold] %-20s %9.2f ms\n", what_,
                   1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
  }
  TraceTimer(const TraceTimer&) = delete;
  TraceTimer& operator=(const TraceTimer&) = delete;

 private:
  const char* what_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace unfold::internal
