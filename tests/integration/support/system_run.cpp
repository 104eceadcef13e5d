#include "system_run.hpp"

#include <unistd.h>

#include <filesystem>

#include "run_files.hpp"

namespace pgpc::it {

namespace {

RunOutcome wait_for(ChildProcess& process, std::chrono::seconds limit, const std::string& out_dir,
                    const std::string& log_file) {
  const auto start = std::chrono::steady_clock::now();
  RunOutcome outcome;
  outcome.out_dir = out_dir;
  if (auto status = process.wait_for(limit)) {
    outcome.status = *status;
  } else {
    outcome.timed_out = true;
    process.kill_and_reap();
    outcome.status = *process.status();
  }
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.output = read_text_file(log_file);
  return outcome;
}

}  // namespace

RunOutcome run_offline(const std::string& deploy, const std::string& out_dir) {
  const std::string log_file = out_dir + ".log";
  ChildProcess offline(
      {bin_dir() + "/gpc_offline", "--deploy", deploy, "--out", out_dir, "--quiet"}, log_file,
      log_file);
  return wait_for(offline, std::chrono::seconds(60), out_dir, log_file);
}

std::unique_ptr<ChildProcess> start_launcher(const LaunchOptions& o, const std::string& log_file) {
  std::vector<std::string> argv = {"python3",
                                   source_path("deploy/launch"),
                                   o.deploy,
                                   "--bin",
                                   o.bin.empty() ? bin_dir() : o.bin,
                                   "--out",
                                   o.out_dir,
                                   "--domain",
                                   std::to_string(o.domain),
                                   "--timeout",
                                   std::to_string(o.launcher_timeout_s),
                                   "--no-progress",
                                   "--no-plots"};
  argv.insert(argv.end(), o.extra_args.begin(), o.extra_args.end());
  return std::make_unique<ChildProcess>(argv, log_file, log_file);
}

RunOutcome run_launcher(const LaunchOptions& options, const std::string& log_file) {
  auto launcher = start_launcher(options, log_file);
  return wait_for(*launcher, options.wait, options.out_dir, log_file);
}

std::vector<std::string> component_command(const std::string& name, const std::string& deploy,
                                           int domain, const std::string& out_dir,
                                           const std::vector<std::string>& prefix) {
  std::vector<std::string> argv = prefix;
  argv.insert(argv.end(), {bin_dir() + "/" + name, "--deploy", deploy, "--domain",
                           std::to_string(domain), "--out", out_dir});
  return argv;
}

bool have_binary(const std::string& name) {
  return access((bin_dir() + "/" + name).c_str(), X_OK) == 0;
}

std::string missing_binaries() {
  std::string missing;
  for (const char* name : {"gpc_offline", "trajectory_planner", "gpc_controller", "drive_allocator",
                           "plant_simulator", "recorder"}) {
    if (!have_binary(name)) missing += std::string(missing.empty() ? "" : ", ") + name;
  }
  if (access(source_path("deploy/launch").c_str(), R_OK) != 0) {
    missing += std::string(missing.empty() ? "" : ", ") + "deploy/launch";
  }
  return missing;
}

}  // namespace pgpc::it
