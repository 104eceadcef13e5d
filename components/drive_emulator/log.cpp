#include "log.hpp"

#include <atomic>
#include <cstdarg>
#include <cstdio>

namespace pgpc::emulator {
namespace {
std::atomic<bool> g_quiet{false};
}

void set_log_quiet(bool quiet) noexcept { g_quiet.store(quiet); }

void log_line(const char* format, ...) {
  if (g_quiet.load()) return;
  char line[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(line, sizeof line, format, args);
  va_end(args);
  std::fprintf(stderr, "[drive_emulator] %s\n", line);
}

}  // namespace pgpc::emulator
