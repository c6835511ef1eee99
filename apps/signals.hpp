#pragma once
// SIGINT / SIGTERM as a request to stop: the handler only sets a flag that the run checks
// every step, so the run stops between steps, writes a checkpoint and exits cleanly.
#include <atomic>

namespace sloshsph::app {

// Installs the handlers (once) and returns the flag they set.
const std::atomic<bool>& install_stop_signal_handlers();

// The signal that set the flag (0: none yet).
int received_stop_signal();

// The conventional shell exit status for dying by that signal: 128 + signal (130, 143).
int exit_status_for_signal(int signal);

}  // namespace sloshsph::app
