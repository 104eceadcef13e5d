#pragma once
// Runs of the whole system for the process-level tests: gpc_offline (the reference), the
// deploy launcher, and single component executables.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "child_process.hpp"

namespace pgpc::it {

/// What a finished (or timed-out, then killed) run left.
struct RunOutcome {
  ExitStatus status;
  bool timed_out = false;
  double wall_s = 0.0;
  std::string out_dir;  ///< the --out folder
  std::string output;   ///< stdout and stderr of the process, interleaved
};

/// gpc_offline --deploy `deploy` --out `out_dir` --quiet.
RunOutcome run_offline(const std::string& deploy, const std::string& out_dir);

struct LaunchOptions {
  std::string deploy;
  std::string out_dir;
  int domain = 0;
  /// The launcher's own --timeout.
  int launcher_timeout_s = 90;
  /// The test's limit: after this the launcher's group and the sweeper's processes are killed.
  std::chrono::seconds wait = std::chrono::seconds(120);
  std::vector<std::string> extra_args;
  /// The launcher's --bin; empty: the build's bin directory.
  std::string bin;
};

/// python3 deploy/launch DEPLOY --bin BIN --out OUT --domain N --timeout T --no-progress, with
/// stdout and stderr into `log_file`.
std::unique_ptr<ChildProcess> start_launcher(const LaunchOptions& options,
                                             const std::string& log_file);
/// start_launcher() and wait for it.
RunOutcome run_launcher(const LaunchOptions& options, const std::string& log_file);

/// A component executable of the build: BIN/<name> --deploy D --domain N --out OUT, with
/// `prefix` put in front (e.g. {"ip", "netns", "exec", "ns"}).
std::vector<std::string> component_command(const std::string& name, const std::string& deploy,
                                           int domain, const std::string& out_dir,
                                           const std::vector<std::string>& prefix = {});

/// True if BIN/<name> exists and is executable.
bool have_binary(const std::string& name);
/// The five component executables and gpc_offline; "" if all are there, else what is missing.
std::string missing_binaries();

}  // namespace pgpc::it
