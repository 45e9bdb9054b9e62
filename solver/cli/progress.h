// Progress on a terminal: one status line on stderr, and Ctrl-C as a cancel.
#pragma once

#include <chrono>

#include "unfold/parameterize.h"

namespace unfold::cli {

// Ctrl-C cancels through the progress callback (exit 4). An ignored SIGINT (nohup, background
// jobs of a non-interactive shell) stays ignored.
void install_sigint_handler();

// One status line on stderr, rewritten with '\r', at most ~10 updates per second.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() { clear(); }

  // The progress callback: false once Ctrl-C was pressed (the solver then returns kCancelled).
  bool update(const Progress& p);
  // Erases the line (before any other message, and at the end).
  void clear();

 private:
  bool enabled_;
  bool shown_ = false;
  Stage last_stage_ = Stage::kValidating;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace unfold::cli
