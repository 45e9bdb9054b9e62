#include "progress.h"

#include <signal.h>

#include <csignal>
#include <cstdio>
#include <cstring>

namespace unfold::cli {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;

extern "C" void on_sigint(int) { g_interrupted = 1; }  // SA_RESETHAND: a second ^C kills

}  // namespace

void install_sigint_handler() {
  struct sigaction old;
  if (sigaction(SIGINT, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) return;
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_sigint;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
}

std::string format_duration(double seconds) {
  if (!(seconds >= 0)) return "?";
  const long long s = static_cast<long long>(seconds + 0.5);
  char out[32];
  if (s >= 3600)
    std::snprintf(out, sizeof out, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(out, sizeof out, "%lld:%02lld", s / 60, s % 60);
  return out;
}

std::string format_progress_line(const Progress& p, const Progress& last, double elapsed_s) {
  char line[200];
  const Progress& counts = p.faces_total > 0 ? p : last;
  if (counts.faces_total > 0) {
    const double f = progress_fraction(counts);
    // Once every face has its layout (packing, the atlas's metrics) the pace of the charts says
    // nothing of the time left: no estimate then.
    const std::string left =
        f < 1 ? "  left " + format_duration(estimate_seconds_left(f, elapsed_s)) : "";
    std::snprintf(line, sizeof line, "unfold: %s  charts %d/%d  faces %.1f%%  elapsed %s%s",
                  StageName(p.stage), counts.charts_done, counts.charts_queued, 100 * f,
                  format_duration(elapsed_s).c_str(), left.c_str());
  } else if (p.stage == Stage::kSolving) {
    std::snprintf(line, sizeof line, "unfold: %s  iteration %d  energy %.9g", StageName(p.stage),
                  p.iteration, p.energy);
  } else {
    std::snprintf(line, sizeof line, "unfold: %s", StageName(p.stage));
  }
  return line;
}

bool ProgressLine::update(const Progress& p) {
  if (g_interrupted) return false;  // the solver returns kCancelled
  if (!enabled_) return true;
  const auto now = std::chrono::steady_clock::now();
  const bool atlas = p.faces_total > 0 || counts_.faces_total > 0;
  if (p.faces_total > 0) counts_ = p;
  const auto interval = atlas ? std::chrono::milliseconds(1000 / kAtlasUpdatesPerSecond)
                              : std::chrono::milliseconds(100);
  if (shown_ && (atlas || p.stage == last_stage_) && now - last_ < interval) return true;
  const std::string line =
      format_progress_line(p, counts_, std::chrono::duration<double>(now - start_).count());
  std::fprintf(stderr, "\r%s\033[K", line.c_str());
  std::fflush(stderr);
  shown_ = true;
  last_stage_ = p.stage;
  last_ = now;
  return true;
}

void ProgressLine::clear() {
  if (!shown_) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  shown_ = false;
}

}  // namespace unfold::cli
