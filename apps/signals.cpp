#include "signals.hpp"

#include <unistd.h>

#include <csignal>

namespace sloshsph::app {
namespace {

// The one process-wide state a signal handler may touch: lock-free atomics.
std::atomic<bool> stop_requested{false};
std::atomic<int> stop_signal{0};
std::atomic<bool> graceful_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

extern "C" void request_stop(int signal) {
  if (!graceful_stop.load() || stop_requested.load()) {
    // Only async-signal-safe calls here: write and _exit.
    static const char message[] = "\nsloshsph: stopped by a signal\n";
    [[maybe_unused]] const ssize_t ignored = ::write(STDERR_FILENO, message, sizeof message - 1);
    ::_exit(128 + signal);
  }
  stop_signal.store(signal);
  stop_requested.store(true);
}

}  // namespace

const std::atomic<bool>& install_stop_signal_handlers() {
  static const bool installed = [] {
    struct sigaction action {};
    action.sa_handler = request_stop;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;  // a write in progress continues; the run stops after the step
    for (const int signal : {SIGINT, SIGTERM, SIGHUP}) sigaction(signal, &action, nullptr);
    std::signal(SIGXFSZ, SIG_IGN);
    return true;
  }();
  (void)installed;
  return stop_requested;
}

void set_graceful_stop(bool graceful) {
  graceful_stop.store(graceful);
}

int received_stop_signal() {
  return stop_signal.load();
}

int exit_status_for_signal(int signal) {
  return 128 + signal;
}

}  // namespace sloshsph::app
