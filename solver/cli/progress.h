// Progress on a terminal: one status line on stderr, and Ctrl-C as a cancel.
#pragma once

#include <chrono>
#include <string>

#include "unfold/parameterize.h"

namespace unfold::cli {

// Ctrl-C cancels through the progress callback (exit 4). An ignored SIGINT (nohup, background
// jobs of a non-interactive shell) stays ignored.
void install_sigint_handler();

// The status line's text for report p, elapsed_s into the job. With an atlas's counts (p's
// faces_total > 0, else the last counts seen, `last`): stage, charts done of charts queued,
// the fraction of faces laid out, elapsed time and the estimate of the time left, e.g.
//   unfold: solving  charts 120/383  faces 41.2%  elapsed 0:12  left 0:17
// otherwise the stage (and the minimiser's iteration and energy while solving).
std::string format_progress_line(const Progress& p, const Progress& last, double elapsed_s);
// m:ss (h:mm:ss from an hour on); "?" for a negative time (no estimate).
std::string format_duration(double seconds);

// One status line on stderr, rewritten with '\r': for a single disc at every stage change and
// at most ~10 times a second within one, for an atlas (whose charts change stage all the time)
// at most kAtlasUpdatesPerSecond times a second.
class ProgressLine {
 public:
  static constexpr int kAtlasUpdatesPerSecond = 4;
  explicit ProgressLine(bool enabled)
      : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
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
  std::chrono::steady_clock::time_point start_, last_{};
  Progress counts_;  // the last report with an atlas's counts
};

}  // namespace unfold::cli
