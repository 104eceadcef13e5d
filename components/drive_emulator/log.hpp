#pragma once
// Log lines of the drive emulator: stderr, one line each, prefixed "[drive_emulator] ".

namespace pgpc::emulator {

void log_line(const char* format, ...) __attribute__((format(printf, 1, 2)));
/// Tests silence the event lines; errors of main() are printed regardless.
void set_log_quiet(bool quiet) noexcept;

}  // namespace pgpc::emulator
