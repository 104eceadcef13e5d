#pragma once
// A flat stats file (DIR/<component>.json, gpc_offline's timing.json): one JSON object, its
// keys in the order added, one a line, scalars by json_text's format and timings as
// {"p50_us", "p90_us", "p99_us", "p99_9_us", "max_us"}. Written whole or not at all (temp file
// and rename).

#include <string>
#include <utility>
#include <vector>

#include "run/percentiles.hpp"

namespace pgpc {

class StatsJson {
 public:
  void add(const std::string& key, double value);
  void add_string(const std::string& key, const std::string& value);
  /// Microseconds: {"p50_us": .., "p90_us": .., "p99_us": .., "p99_9_us": .., "max_us": ..}.
  void add(const std::string& key, const Percentiles& p);
  /// A value already in JSON (an object or array the caller formatted).
  void add_json(const std::string& key, std::string json);
  /// other's entries after these, in their order.
  void append(const StatsJson& other);

  /// "{\n  \"key\": value,\n ...\n}\n".
  std::string text() const;
  void write(const std::string& path) const;  ///< atomically; throws on failure

 private:
  std::vector<std::pair<std::string, std::string>> entries_;
};

/// {"p50_us": .., "p90_us": .., "p99_us": .., "p99_9_us": .., "max_us": ..} (json_number each).
std::string percentiles_json(const Percentiles& p);

}  // namespace pgpc
