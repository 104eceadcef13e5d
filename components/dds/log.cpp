#include "dds/log.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <mutex>

namespace pgpc::dds {
namespace {

constexpr std::size_t kMaxComponent = 63;
constexpr std::size_t kMaxLine = 1024;

std::mutex g_log_mutex;
char g_component[kMaxComponent + 1] = "pgpc";

enum class Level { kInfo, kWarn, kError };

void write_line(Level level, const char* format, std::va_list args) noexcept {
  const char* label = level == Level::kWarn ? "warning: " : level == Level::kError ? "error: " : "";
  std::lock_guard<std::mutex> lock(g_log_mutex);
  char line[kMaxLine];
  const int prefix = std::snprintf(line, sizeof line, "[%s] %s", g_component, label);
  std::size_t used = prefix > 0 ? std::min(static_cast<std::size_t>(prefix), kMaxLine - 2) : 0;
  const int body = std::vsnprintf(line + used, kMaxLine - 1 - used, format, args);
  if (body > 0) used = std::min(used + static_cast<std::size_t>(body), kMaxLine - 2);
  line[used] = '\n';
  std::fwrite(line, 1, used + 1, stderr);
  std::fflush(stderr);
}

}  // namespace

void set_log_component(std::string_view component) {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  const std::size_t n = std::min(component.size(), kMaxComponent);
  std::memcpy(g_component, component.data(), n);
  g_component[n] = '\0';
}

void log_info(const char* format, ...) noexcept {
  std::va_list args;
  va_start(args, format);
  write_line(Level::kInfo, format, args);
  va_end(args);
}

void log_warn(const char* format, ...) noexcept {
  std::va_list args;
  va_start(args, format);
  write_line(Level::kWarn, format, args);
  va_end(args);
}

void log_error(const char* format, ...) noexcept {
  std::va_list args;
  va_start(args, format);
  write_line(Level::kError, format, args);
  va_end(args);
}

}  // namespace pgpc::dds
