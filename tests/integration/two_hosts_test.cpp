// Two hosts on one machine: network namespaces joined by a veth pair. The controller and the
// allocator run in one ("controller host"), the planner, the plant and the recorder in the other
// ("robot host"), over UDP only (dds.transport: udp), in lockstep. The recorder's log must equal
// gpc_offline's. Discovery crosses the veth by multicast (a 224.0.0.0/4 route on the veth in
// each namespace; there is no default route). Skipped where `ip netns add` is not permitted.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "log_compare.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 116;

/// Runs `ip ARGS...`; its exit status, output into `log`.
ExitStatus ip(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv = {"ip"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess process(argv, log, log);
  const auto status = process.wait_for(10s);
  return status ? *status : ExitStatus{};
}

/// Two namespaces and the veth pair between them; deleted on destruction (the veth goes with
/// them).
class TwoHosts {
 public:
  explicit TwoHosts(const std::string& log) : log_(log) {
    const std::string id = std::to_string(getpid());
    ns_ = {"pgpc_it_" + id + "_ctl", "pgpc_it_" + id + "_robot"};
    veth_ = {"pgc" + id, "pgr" + id};  // under IFNAMSIZ (15) for any pid
  }
  ~TwoHosts() {
    for (const std::string& ns : created_) ip({"netns", "del", ns}, log_);
    ip({"link", "del", veth_[0]}, log_);  // only if it never moved into a namespace
  }
  TwoHosts(const TwoHosts&) = delete;
  TwoHosts& operator=(const TwoHosts&) = delete;

  /// False if the first `ip netns add` is refused (no privilege): the test skips.
  bool create_namespaces() {
    for (const std::string& ns : ns_) {
      if (!ip({"netns", "add", ns}, log_).ok()) return false;
      created_.push_back(ns);
    }
    return true;
  }

  /// The veth pair, 10.231.0.1/24 (controller host) and .2 (robot host), lo up, multicast
  /// routed over the veth. "" on success, else the command that failed.
  std::string connect() {
    const std::vector<std::vector<std::string>> steps = {
        {"link", "add", veth_[0], "type", "veth", "peer", "name", veth_[1]},
        {"link", "set", veth_[0], "netns", ns_[0]},
        {"link", "set", veth_[1], "netns", ns_[1]},
        {"-n", ns_[0], "addr", "add", "10.231.0.1/24", "dev", veth_[0]},
        {"-n", ns_[1], "addr", "add", "10.231.0.2/24", "dev", veth_[1]},
        {"-n", ns_[0], "link", "set", "lo", "up"},
        {"-n", ns_[1], "link", "set", "lo", "up"},
        {"-n", ns_[0], "link", "set", veth_[0], "up"},
        {"-n", ns_[1], "link", "set", veth_[1], "up"},
        {"-n", ns_[0], "route", "add", "224.0.0.0/4", "dev", veth_[0]},
        {"-n", ns_[1], "route", "add", "224.0.0.0/4", "dev", veth_[1]},
    };
    for (const auto& step : steps) {
      if (!ip(step, log_).ok()) {
        std::string text = "ip";
        for (const std::string& a : step) text += " " + a;
        return text;
      }
    }
    return "";
  }

  std::vector<std::string> exec_in_controller_host() const {
    return {"ip", "netns", "exec", ns_[0]};
  }
  std::vector<std::string> exec_in_robot_host() const { return {"ip", "netns", "exec", ns_[1]}; }

 private:
  std::string log_;
  std::vector<std::string> ns_, veth_, created_;
};

TEST(TwoHosts, LockstepOverUdpAcrossAVethReproducesGpcOffline) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("two_hosts");
  TwoHosts hosts(dir.file("ip.log"));  // before the sweeper: namespaces go after the processes
  if (!hosts.create_namespaces()) {
    GTEST_SKIP() << "`ip netns add` is not permitted here (needs CAP_SYS_ADMIN): "
                 << read_text_file(dir.file("ip.log"));
  }
  const std::string failed = hosts.connect();
  ASSERT_EQ(failed, "") << read_text_file(dir.file("ip.log"));
  ProcessSweeper sweeper(dir.path());

  const RunOutcome offline = run_offline(source_path("deploy/sim.yaml"), dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;

  DeployConfig deploy = load_deploy(source_path("deploy/sim.yaml"));
  ASSERT_EQ(deploy.timing, TimingMode::kLockstep);
  deploy.transport = "udp";
  const std::string deploy_file = write_deploy_file(dir.file("two_hosts.yaml"), deploy, kDomain);
  std::string out;

  struct Placement {
    const char* name;
    bool controller_host;
  };
  const std::vector<Placement> placements = {{"recorder", false},
                                             {"trajectory_planner", false},
                                             {"gpc_controller", true},
                                             {"drive_allocator", true},
                                             {"plant_simulator", false}};
  std::string run_dir;
  const auto log_of = [&](const char* name) {
    return std::string(name) + ":\n" +
           tail_lines(read_text_file(run_dir + "/" + std::string(name) + ".log"), 15);
  };
  // As the launcher does: a start-up that failed on a stalled DDS Security handshake (a Fast DDS
  // 2.9.1 fault, deploy/README.md) is started again, up to 3 attempts.
  const auto start = std::chrono::steady_clock::now();
  for (int attempt = 1;; ++attempt) {
    run_dir = dir.file("attempt-" + std::to_string(attempt));
    out = run_dir + "/run";
    std::filesystem::create_directories(out);
    std::vector<std::unique_ptr<ChildProcess>> processes;
    for (const Placement& p : placements) {
      const auto prefix =
          p.controller_host ? hosts.exec_in_controller_host() : hosts.exec_in_robot_host();
      const std::string log = run_dir + "/" + std::string(p.name) + ".log";
      processes.push_back(std::make_unique<ChildProcess>(
          component_command(p.name, deploy_file, kDomain, out, prefix), log, log));
    }
    // The plant ends the run; the others stop when they see it STOPPED.
    std::vector<std::optional<ExitStatus>> statuses(placements.size());
    for (std::size_t i = placements.size(); i-- > 0;) {  // the plant first
      statuses[i] = processes[i]->wait_for(i + 1 == placements.size() ? 90s : 15s);
    }
    bool stalled = false;
    for (const Placement& p : placements) {
      stalled = stalled || read_text_file(run_dir + "/" + std::string(p.name) + ".log")
                                   .find("DDS Security authentication handshake stalled") !=
                               std::string::npos;
    }
    if (stalled && attempt < 3) {
      std::printf("[ RETRY    ] attempt %d: a stalled DDS Security handshake; starting again\n",
                  attempt);
      continue;  // the ChildProcess destructors kill and reap what is left
    }
    report_measurement("start_attempts", attempt, "");
    for (std::size_t i = placements.size(); i-- > 0;) {
      ASSERT_TRUE(statuses[i].has_value()) << placements[i].name << " did not stop\n"
                                           << log_of(placements[i].name)
                                           << log_of("plant_simulator");
      EXPECT_TRUE(statuses[i]->ok()) << placements[i].name << ": " << statuses[i]->describe()
                                     << "\n"
                                     << log_of(placements[i].name);
    }
    break;
  }
  report_measurement(
      "wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
      "s");

  const std::string log = out + "/log.csv";
  ASSERT_TRUE(std::filesystem::is_regular_file(log)) << log_of("recorder");
  const LogComparison diff = compare_logs(dir.file("offline/log.csv"), log, 1e-9);
  report_measurement("samples", static_cast<double>(diff.rows_candidate), "");
  report_measurement("max_true_pose_diff", diff.max_true_pose, "m");
  report_measurement("max_torque_diff", diff.max_torque, "N m");
  report_measurement("log_csv_byte_identical", diff.byte_identical ? "yes" : "no");
  EXPECT_EQ(diff.rows_candidate, diff.rows_reference) << diff.describe();
  EXPECT_LE(diff.max_any(), 1e-9) << diff.describe();
  EXPECT_EQ(diff.k_mismatches + diff.status_mismatches, 0u) << diff.describe();
}

}  // namespace
}  // namespace pgpc::it
