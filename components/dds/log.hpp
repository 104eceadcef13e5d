#pragma once
// Component logging: one line per call to stderr, "[component] message" (warnings and errors
// say so after the prefix). Each line is formatted into a stack buffer and written with one
// write under a mutex, so lines of several threads never interleave and nothing is
// allocated: a hot loop may log a dropped message. Lines longer than 1 KiB are cut.

#include <string_view>

#if defined(__GNUC__)
#define PGPC_PRINTF_FORMAT(fmt, args) __attribute__((format(printf, fmt, args)))
#else
#define PGPC_PRINTF_FORMAT(fmt, args)
#endif

namespace pgpc::dds {

/// Sets the prefix (at most 63 characters are kept). Call once at start-up; until then the
/// prefix is "[pgpc]".
void set_log_component(std::string_view component);

void log_info(const char* format, ...) noexcept PGPC_PRINTF_FORMAT(1, 2);
void log_warn(const char* format, ...) noexcept PGPC_PRINTF_FORMAT(1, 2);
void log_error(const char* format, ...) noexcept PGPC_PRINTF_FORMAT(1, 2);

}  // namespace pgpc::dds
