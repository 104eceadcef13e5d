#pragma once
// Files of one process-level test: its temp dir, deploy files written for it, JSON results.
//
// Paths inside a deploy file are relative to the file's folder, so a deploy file written into
// a temp dir holds absolute paths only: write_deploy_file() takes a DeployConfig loaded (and
// resolved) by the core loader from one of the repository's deploy files, changed by the test.

#include <optional>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "config/deploy_config.hpp"

namespace pgpc::it {

/// The source tree and the build's bin/ (compile definitions of the test target; the
/// environment variable PGPC_TEST_BIN_DIR, when set, names another bin/, e.g. to run a test
/// against the executables of an older build).
std::string source_dir();
std::string bin_dir();
/// A file of the source tree, e.g. source_path("deploy/sim.yaml").
std::string source_path(const std::string& relative);

/// A fresh directory /tmp/pgpc_it.<label>.XXXXXX; removed at the end of the test if the test
/// passed, kept (and its path printed) if it failed. Its path is unique, so it doubles as the
/// token that finds the test's processes by command line.
class TempDir {
 public:
  explicit TempDir(const std::string& label);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const noexcept { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// Loads a deploy file with the core's strict loader (paths come back absolute).
DeployConfig load_deploy(const std::string& file);

/// Writes `deploy` as a deploy file (absolute paths, dds.domain_id = `domain`), plus
/// `extra_yaml` appended verbatim (e.g. an unknown key). Returns `path`.
std::string write_deploy_file(const std::string& path, const DeployConfig& deploy, int domain,
                              const std::string& extra_yaml = "");

/// Runs deploy/security/make_security DIR once per process and directory (idempotent: the CAs,
/// identities, governance and permissions of the deployment; throws if it fails).
/// write_deploy_file() calls it for a deployment with security on.
void ensure_security_files(const std::string& dir);

/// Writes `text` to `path` (throws std::runtime_error if it cannot).
void write_text_file(const std::string& path, const std::string& text);

/// A JSON file parsed with yaml-cpp (JSON is YAML flow style); a null node if missing or
/// unparsable.
YAML::Node load_json(const std::string& path);

/// The value at an exact dotted path of maps under `node`: json_at(run, "summary.samples") is
/// run["summary"]["samples"], never a "samples" elsewhere in the tree. A null node where a step
/// is missing or not a map.
YAML::Node json_at(const YAML::Node& node, const std::string& path);
/// json_at(node, path) as a number; nullopt where it is missing, not a scalar or not a number
/// (e.g. null).
std::optional<double> number_at(const YAML::Node& node, const std::string& path);

/// A measured number: RecordProperty(key) (ctest's XML output) and a "[ MEASURED ]" line on
/// stdout, so the figures show in the test log whether the test passes or fails.
void report_measurement(const std::string& key, double value, const std::string& unit);
void report_measurement(const std::string& key, const std::string& value);

/// The last `n` lines of `text`, for failure messages.
std::string tail_lines(const std::string& text, std::size_t n);

/// /dev/shm/fast_datasharing_* now (Fast DDS data-sharing segments; a killed process leaves
/// its own behind): compare before and after a run.
std::set<std::string> data_sharing_files();

}  // namespace pgpc::it
