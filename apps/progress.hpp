#pragma once
// Progress on stderr: one updating line on a terminal, periodic log lines otherwise.
#include <chrono>

#include "sloshsph/run.hpp"

namespace sloshsph::app {

class ProgressPrinter {
 public:
  explicit ProgressPrinter(double log_interval_seconds);
  void operator()(const ProgressInfo& info);
  void finish();

 private:
  bool terminal_;
  double interval_;
  double last_print_ = -1e300;
  bool dirty_ = false;
};

std::string format_duration(double seconds);

}  // namespace sloshsph::app
