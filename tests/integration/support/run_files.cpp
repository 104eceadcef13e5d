#include "run_files.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "run/realtime.hpp"

namespace pgpc::it {

std::string source_dir() { return PGPC_SOURCE_DIR; }
std::string bin_dir() {
  const char* other = std::getenv("PGPC_TEST_BIN_DIR");
  return other != nullptr && *other != '\0' ? other : PGPC_BIN_DIR;
}
std::string source_path(const std::string& relative) { return source_dir() + "/" + relative; }

TempDir::TempDir(const std::string& label) {
  std::string pattern = "/tmp/pgpc_it." + label + ".XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (mkdtemp(buffer.data()) == nullptr) throw std::runtime_error("mkdtemp " + pattern + " failed");
  path_ = buffer.data();
}

TempDir::~TempDir() {
  if (::testing::Test::HasFailure()) {
    std::fprintf(stderr, "[  KEPT    ] %s (the test failed: logs and results are there)\n",
                 path_.c_str());
    return;
  }
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

DeployConfig load_deploy(const std::string& file) { return load_deploy_config(file); }

namespace {
// A YAML double-quoted scalar.
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string number(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}
}  // namespace

std::string write_deploy_file(const std::string& path, const DeployConfig& d, int domain,
                              const std::string& extra_yaml) {
  std::ostringstream y;
  y << "# Written by a process-level integration test from " << d.source << "\n"
    << "name: " << quoted(d.name) << "\n"
    << "Ts: " << number(d.Ts) << "\n"
    << "timing: " << to_string(d.timing) << "\n"
    << "command_timeout: " << number(d.command_timeout) << "\n"
    << "robot: " << quoted(d.robot) << "\n"
    << "following_error: {enabled: " << (d.supervision.following_error ? "true" : "false")
    << ", position: " << number(d.supervision.position_window)
    << ", orientation: " << number(d.supervision.orientation_window)
    << ", time: " << number(d.supervision.following_error_time) << "}\n"
    << "limit_hit_share: " << number(d.supervision.limit_hit_share) << "\n"
    << "realtime: {priority: " << d.realtime.priority
    << ", lock_memory: " << (d.realtime.lock_memory ? "true" : "false");
  if (!d.realtime.cpus.empty()) y << ", cpus: " << cpu_list_json(d.realtime.cpus);
  y << "}\n"
    << "lockstep: {priority: " << d.lockstep.priority << "}\n"
    << "dds:\n"
    << "  domain_id: " << domain << "\n"
    << "  qos_profiles: " << quoted(d.qos_profiles) << "\n"
    << "  transport: " << d.transport << "\n";
  if (d.discovery == "server") {
    y << "  discovery: {mode: server, server: " << quoted(d.discovery_server)
      << ", external: " << (d.discovery_server_external ? "true" : "false") << "}\n";
  } else if (d.discovery == "peers") {
    y << "  discovery: {mode: peers, peers: [";
    for (std::size_t i = 0; i < d.discovery_peers.size(); ++i) {
      y << (i ? ", " : "") << quoted(d.discovery_peers[i]);
    }
    y << "]}\n";
  }
  if (d.security.enabled) {
    ensure_security_files(d.security.dir);
    y << "security: {dir: " << quoted(d.security.dir) << "}\n";
  } else {
    y << "security: {enabled: false}\n";
  }
  const auto cpus = [&d](const char* entry) {
    for (const auto& [name, list] : d.realtime.process_cpus) {
      if (name == entry) return ", cpus: " + cpu_list_json(list);
    }
    return std::string();
  };
  y << "processes:\n"
    << "  trajectory_planner: {config: " << quoted(d.trajectory) << cpus("trajectory_planner")
    << "}\n"
    << "  gpc_controller: {config: " << quoted(d.controller) << cpus("gpc_controller") << "}\n"
    << "  drive_allocator: {config: " << quoted(d.allocator) << cpus("drive_allocator") << "}\n"
    << "  plant: {component: " << to_string(d.plant_component) << ", config: " << quoted(d.plant)
    << cpus("plant");
  if (!d.stand_in_component.empty()) {
    y << ", stand_in: {component: " << d.stand_in_component
      << ", config: " << quoted(d.stand_in_config) << "}";
  }
  y << "}\n" << extra_yaml;
  write_text_file(path, y.str());
  return path;
}

void ensure_security_files(const std::string& dir) {
  static std::mutex mutex;
  static std::set<std::string> made;
  std::lock_guard<std::mutex> lock(mutex);
  if (made.count(dir) != 0) return;
  if (dir.empty()) throw std::runtime_error("ensure_security_files: no security.dir");
  // The script locks DIR itself (flock): tests of several processes may run it at once.
  const std::string command =
      "'" + source_path("deploy/security/make_security") + "' '" + dir + "' >/dev/null 2>&1";
  if (std::system(command.c_str()) != 0) {
    throw std::runtime_error("deploy/security/make_security " + dir + " failed (see " + dir +
                             "/openssl.log)");
  }
  made.insert(dir);
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

YAML::Node load_json(const std::string& path) {
  try {
    if (!std::filesystem::is_regular_file(path)) return YAML::Node();
    return YAML::LoadFile(path);
  } catch (const std::exception&) {
    return YAML::Node();
  }
}

YAML::Node json_at(const YAML::Node& node, const std::string& path) {
  YAML::Node at = node;
  std::size_t begin = 0;
  while (true) {
    if (!at || !at.IsMap()) return YAML::Node();
    const std::size_t end = path.find('.', begin);
    const std::string key = path.substr(begin, end == std::string::npos ? end : end - begin);
    // The const operator[] looks up without inserting; reset() rebinds `at` (operator= would
    // assign into the tree).
    const YAML::Node& parent = at;
    const YAML::Node child = parent[key];
    if (!child) return YAML::Node();
    at.reset(child);
    if (end == std::string::npos) return at;
    begin = end + 1;
  }
}

std::optional<double> number_at(const YAML::Node& node, const std::string& path) {
  const YAML::Node value = json_at(node, path);
  if (!value || !value.IsScalar()) return std::nullopt;
  try {
    return value.as<double>();
  } catch (const std::exception&) {
    return std::nullopt;  // e.g. null
  }
}

void report_measurement(const std::string& key, double value, const std::string& unit) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  ::testing::Test::RecordProperty(key, std::string(buffer) + (unit.empty() ? "" : " " + unit));
  std::printf("[ MEASURED ] %s = %s %s\n", key.c_str(), buffer, unit.c_str());
  std::fflush(stdout);
}

void report_measurement(const std::string& key, const std::string& value) {
  ::testing::Test::RecordProperty(key, value);
  std::printf("[ MEASURED ] %s = %s\n", key.c_str(), value.c_str());
  std::fflush(stdout);
}

std::string tail_lines(const std::string& text, std::size_t n) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::string out;
  for (std::size_t i = lines.size() > n ? lines.size() - n : 0; i < lines.size(); ++i) {
    out += lines[i] + "\n";
  }
  return out;
}

std::set<std::string> data_sharing_files() {
  std::set<std::string> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("fast_datasharing_", 0) == 0) files.insert(name);
  }
  return files;
}

}  // namespace pgpc::it
