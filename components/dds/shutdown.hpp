#pragma once
// Clean stop on SIGINT and SIGTERM.
//
// The handler only stores an atomic flag and writes one byte to a pipe (both
// async-signal-safe). A watcher thread reads the pipe and triggers one process-wide Fast DDS
// GuardCondition that every Reader's WaitSet has attached, so a Reader::wait() blocked for
// its full timeout returns kStopped at once. Loops check stop_requested() each sample.
//
// The handlers are installed with SA_RESETHAND: a second Ctrl-C ends the process at once, so
// a stop that hangs can still be broken.

namespace pgpc::dds {

/// Installs the SIGINT and SIGTERM handlers (again after a signal: they reset themselves) and
/// starts the watcher thread once. Throws std::runtime_error if the pipe or the handlers
/// cannot be set up.
void install_signal_handlers();

/// True once a signal arrived or request_stop() was called.
bool stop_requested() noexcept;

/// Asks every loop to stop and wakes every Reader::wait(), as a signal does. Not for use in a
/// signal handler.
void request_stop() noexcept;

/// The signal that asked for the stop (SIGINT, SIGTERM), 0 if none did. Lets main() return
/// 128 + signal as shells expect.
int stop_signal() noexcept;

/// Tests only: forgets a stop request so the next test starts clean.
void clear_stop_request() noexcept;

}  // namespace pgpc::dds
