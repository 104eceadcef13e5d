#include "run/stats_json.hpp"

#include "config/atomic_file.hpp"
#include "config/json_text.hpp"

namespace pgpc {

std::string percentiles_json(const Percentiles& p) {
  return "{\"p50_us\": " + json_number(p.p50) + ", \"p90_us\": " + json_number(p.p90) +
         ", \"p99_us\": " + json_number(p.p99) + ", \"p99_9_us\": " + json_number(p.p999) +
         ", \"max_us\": " + json_number(p.max) + "}";
}

void StatsJson::add(const std::string& key, double value) { add_json(key, json_number(value)); }

void StatsJson::add_string(const std::string& key, const std::string& value) {
  add_json(key, json_string(value));
}

void StatsJson::add(const std::string& key, const Percentiles& p) {
  add_json(key, percentiles_json(p));
}

void StatsJson::add_json(const std::string& key, std::string json) {
  entries_.emplace_back(key, std::move(json));
}

void StatsJson::append(const StatsJson& other) {
  entries_.insert(entries_.end(), other.entries_.begin(), other.entries_.end());
}

std::string StatsJson::text() const {
  std::string out = "{";
  const char* separator = "\n  ";
  for (const auto& [key, value] : entries_) {
    out += separator + json_string(key) + ": " + value;
    separator = ",\n  ";
  }
  out += "\n}\n";
  return out;
}

void StatsJson::write(const std::string& path) const { write_file_atomically(path, text()); }

}  // namespace pgpc
