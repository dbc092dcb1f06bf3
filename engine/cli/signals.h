// SIGINT and SIGTERM during a render (docs/OUTPUTS.md, "Signals"): the first asks the
// render to stop at its next progress point (the caller throws apm::Interrupted); the
// second removes this process's temporaries and exits at once.
#pragma once

namespace apm::cli {

// Takes SIGINT and SIGTERM for the whole process; call it before any thread starts.
void install_signal_handlers();
// The first signal received, or 0.
int received_signal();
// Throws apm::Interrupted if a signal was received.
void throw_if_interrupted();
// The exit status for an interrupted render: 128 + the signal (130, 143).
int interrupted_exit_code();

}  // namespace apm::cli
