#pragma once
// Result files that a crash cannot leave half-written: the text goes to `path`.part, is
// fsync'ed, then renamed over `path` (rename is atomic within a file system), so a reader sees
// the old file, no file, or the whole new one. Used for summary.json, the stats files and every
// file gpc_offline writes; log.csv of a DDS run is streamed instead (run/run_log.hpp, CsvStream).

#include <cstddef>
#include <string>

namespace pgpc {

/// Throws std::runtime_error naming the path and the reason; no .part file is left behind.
void write_file_atomically(const std::string& path, const std::string& text);

/// Writes all of [data, data + size) to the file descriptor (short writes continued, EINTR
/// retried); false on an error (errno says which).
bool write_all(int fd, const char* data, std::size_t size);

}  // namespace pgpc
