#include "signals.hpp"

#include <csignal>

namespace sloshsph::app {
namespace {

// The one process-wide state a signal handler may touch: lock-free atomics.
std::atomic<bool> stop_requested{false};
std::atomic<int> stop_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

extern "C" void request_stop(int signal) {
  stop_signal.store(signal);
  stop_requested.store(true);
}

}  // namespace

const std::atomic<bool>& install_stop_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = request_stop;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // a write in progress continues; the run stops after the step
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  return stop_requested;
}

int received_stop_signal() {
  return stop_signal.load();
}

int exit_status_for_signal(int signal) {
  return 128 + signal;
}

}  // namespace sloshsph::app
