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

bool ProgressLine::update(const Progress& p) {
  if (g_interrupted) return false;  // the solver returns kCancelled
  if (!enabled_) return true;
  const auto now = std::chrono::steady_clock::now();
  if (shown_ && p.stage == last_stage_ && now - last_ < std::chrono::milliseconds(100)) {
    return true;
  }
  char line[160];
  if (p.stage == Stage::kSolving) {
    std::snprintf(line, sizeof line, "unfold: %s  iteration %d  energy %.9g", StageName(p.stage),
                  p.iteration, p.energy);
  } else {
    std::snprintf(line, sizeof line, "unfold: %s", StageName(p.stage));
  }
  std::fprintf(stderr, "\r%s\033[K", line);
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
