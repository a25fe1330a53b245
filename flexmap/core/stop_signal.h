#pragma once
// SIGINT and SIGTERM as a request to stop at the next safe point (docs/reliability.md): the first
// signal sets a flag that long-running loops poll (the trainer checks it after every step, writes
// a checkpoint and returns); a second one ends the process at once with the signal's default
// action. The handler only sets the flag and writes one line to stderr (async-signal-safe).
namespace flexmap {

// Installs the handlers (idempotent).
void install_stop_handlers();

// The signal that asked to stop (SIGINT, SIGTERM), 0 when none has.
int stop_requested();

// "SIGINT", "SIGTERM", or "signal <n>".
const char* stop_signal_name(int signal);

}  // namespace flexmap
