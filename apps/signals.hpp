#pragma once
// SIGINT, SIGTERM and SIGHUP. While a run steps (graceful mode) the first one only sets a flag
// that the run checks every step, so the run stops between steps, writes a checkpoint and exits
// cleanly. Outside the stepping (set-up, restore, movie encoding: nothing a checkpoint would
// keep) and on a second signal the process stops at once, with the shell's status 128 + signal.
// SIGXFSZ is ignored: a file-size limit then fails the write (EFBIG), which the run reports as
// an output error, instead of killing the process without a word.
#include <atomic>

namespace sloshsph::app {

// Installs the handlers (once; in immediate mode) and returns the flag they set.
const std::atomic<bool>& install_stop_signal_handlers();

// graceful: a first signal requests a stop; otherwise every signal stops the process at once.
void set_graceful_stop(bool graceful);

// The signal that set the flag (0: none yet).
int received_stop_signal();

// The conventional shell exit status for dying by that signal: 128 + signal (130, 143).
int exit_status_for_signal(int signal);

}  // namespace sloshsph::app
