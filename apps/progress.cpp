#include "progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace sloshsph::app {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = std::lround(seconds);
  char text[32];
  if (s >= 3600) {
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  } else {
    std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  }
  return text;
}

ProgressPrinter::ProgressPrinter(double log_interval_seconds)
    : terminal_(isatty(STDERR_FILENO) != 0), interval_(terminal_ ? 0.25 : log_interval_seconds) {}

void ProgressPrinter::operator()(const ProgressInfo& info) {
  if (info.wall_seconds - last_print_ < interval_) return;
  last_print_ = info.wall_seconds;
  char line[256];
  std::snprintf(line, sizeof line,
                "[%s %zu/%zu] t = %.4f / %.3f s  step %llu  %.0f steps/s  elapsed %s  ETA %s",
                info.phase.c_str(), info.phase_index + 1, info.phase_count, info.time,
                info.duration, static_cast<unsigned long long>(info.step), info.steps_per_second,
                format_duration(info.wall_seconds).c_str(),
                format_duration(info.eta_seconds).c_str());
  if (terminal_) {
    std::fprintf(stderr, "\r%s\033[K", line);
    dirty_ = true;
  } else {
    std::fprintf(stderr, "%s\n", line);
  }
  std::fflush(stderr);
}

void ProgressPrinter::finish() {
  if (terminal_ && dirty_) std::fprintf(stderr, "\n");
  dirty_ = false;
}

}  // namespace sloshsph::app
