// Two hosts on one machine: network namespaces on a switch (a bridge in a namespace of its own,
// a veth pair from each host to it). The controller and the allocator run in one ("controller
// host"), the planner, the plant and the recorder in the other ("robot host"), over UDP only
// (dds.transport: udp), in lockstep. The recorder's log must equal gpc_offline's. Discovery, by
// dds.discovery.mode:
//   multicast  across the switch (a 224.0.0.0/4 route on each host's veth; no default route);
//   server     multicast off on the veths, through a Fast DDS Discovery Server in a third
//              namespace ("discovery host", fast-discovery-server -i 0), security off (Fast DDS
//              2.9 has no secure discovery server);
//   peers      multicast off, static unicast locators of both hosts, DDS Security on.
// Skipped where `ip netns add` is not permitted.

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

/// Runs `ip ARGS...`; its exit status, output into `log`.
ExitStatus ip(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv = {"ip"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess process(argv, log, log);
  const auto status = process.wait_for(10s);
  return status ? *status : ExitStatus{};
}

enum class Mode { kMulticast, kServer, kPeers };

constexpr const char* kControllerIp = "10.231.0.1";
constexpr const char* kRobotIp = "10.231.0.2";
constexpr const char* kDiscoveryIp = "10.231.0.3";

/// The host namespaces (controller, robot, discovery) and the switch namespace with its bridge;
/// deleted on destruction (the veths go with them).
class Hosts {
 public:
  explicit Hosts(const std::string& log) : log_(log) {
    const std::string id = std::to_string(getpid());
    ns_ = {"pgpc_it_" + id + "_ctl", "pgpc_it_" + id + "_robot", "pgpc_it_" + id + "_ds"};
    switch_ = "pgpc_it_" + id + "_sw";
    host_veth_ = {"pgc" + id, "pgr" + id, "pgd" + id};  // under IFNAMSIZ (15) for any pid
    switch_veth_ = {"pwc" + id, "pwr" + id, "pwd" + id};
  }
  ~Hosts() {
    for (const std::string& ns : created_) ip({"netns", "del", ns}, log_);
  }
  Hosts(const Hosts&) = delete;
  Hosts& operator=(const Hosts&) = delete;

  /// False if the first `ip netns add` is refused (no privilege): the test skips.
  bool create_namespaces() {
    std::vector<std::string> all = ns_;
    all.push_back(switch_);
    for (const std::string& ns : all) {
      if (!ip({"netns", "add", ns}, log_).ok()) return false;
      created_.push_back(ns);
    }
    return true;
  }

  /// 10.231.0.1/24 (controller host), .2 (robot host), .3 (discovery host) on one bridge, lo up;
  /// multicast routed over the veths, or (multicast: false) the veths' multicast flag off and no
  /// route for it. "" on success, else the command that failed.
  std::string connect(bool multicast) {
    const std::vector<const char*> ips = {kControllerIp, kRobotIp, kDiscoveryIp};
    std::vector<std::vector<std::string>> steps = {
        {"-n", switch_, "link", "add", "br0", "type", "bridge"},
        {"-n", switch_, "link", "set", "br0", "up"},
    };
    for (std::size_t i = 0; i < ns_.size(); ++i) {
      const std::string& ns = ns_[i];
      const std::string& dev = host_veth_[i];
      const std::vector<std::vector<std::string>> host = {
          {"-n", switch_, "link", "add", switch_veth_[i], "type", "veth", "peer", "name", dev},
          {"-n", switch_, "link", "set", dev, "netns", ns},
          {"-n", switch_, "link", "set", switch_veth_[i], "master", "br0"},
          {"-n", switch_, "link", "set", switch_veth_[i], "up"},
          {"-n", ns, "addr", "add", std::string(ips[i]) + "/24", "dev", dev},
          {"-n", ns, "link", "set", "lo", "up"},
          {"-n", ns, "link", "set", dev, "up"},
          multicast ? std::vector<std::string>{"-n", ns, "route", "add", "224.0.0.0/4", "dev", dev}
                    : std::vector<std::string>{"-n", ns, "link", "set", dev, "multicast", "off"},
      };
      steps.insert(steps.end(), host.begin(), host.end());
    }
    for (const auto& step : steps) {
      if (!ip(step, log_).ok()) {
        std::string text = "ip";
        for (const std::string& a : step) text += " " + a;
        return text;
      }
    }
    return "";
  }

  std::vector<std::string> exec_in(std::size_t host) const {
    return {"ip", "netns", "exec", ns_[host]};
  }
  static constexpr std::size_t kController = 0, kRobot = 1, kDiscovery = 2;

 private:
  std::string log_;
  std::vector<std::string> ns_, host_veth_, switch_veth_, created_;
  std::string switch_;
};

/// The run across the hosts for `mode`, checked against gpc_offline's log of `deploy_source`.
void run_across_hosts(Mode mode, const std::string& deploy_source, int domain) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("two_hosts");
  Hosts hosts(dir.file("ip.log"));  // before the sweeper: namespaces go after the processes
  if (!hosts.create_namespaces()) {
    GTEST_SKIP() << "`ip netns add` is not permitted here (needs CAP_SYS_ADMIN): "
                 << read_text_file(dir.file("ip.log"));
  }
  const std::string failed = hosts.connect(mode == Mode::kMulticast);
  ASSERT_EQ(failed, "") << read_text_file(dir.file("ip.log"));
  ProcessSweeper sweeper(dir.path());

  const RunOutcome offline = run_offline(source_path(deploy_source), dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;

  DeployConfig deploy = load_deploy(source_path(deploy_source));
  ASSERT_EQ(deploy.timing, TimingMode::kLockstep);
  deploy.transport = "udp";
  std::unique_ptr<ChildProcess> server;
  if (mode == Mode::kServer) {
    deploy.security.enabled = false;  // Fast DDS 2.9: no secure discovery server
    deploy.discovery = "server";
    deploy.discovery_server = std::string(kDiscoveryIp) + ":11811";
    deploy.discovery_server_external = true;  // this test starts it, in its own namespace
    std::vector<std::string> argv = hosts.exec_in(Hosts::kDiscovery);
    // The server itself (fastdds discovery is a wrapper that leaves it behind on SIGTERM).
    for (const char* a : {"fast-discovery-server", "-i", "0", "-l", kDiscoveryIp, "-p", "11811"}) {
      argv.emplace_back(a);
    }
    server = std::make_unique<ChildProcess>(argv, dir.file("discovery_server.log"),
                                            dir.file("discovery_server.log"));
  } else if (mode == Mode::kPeers) {
    ASSERT_TRUE(deploy.security.enabled) << deploy_source << ": the peers run is the secure one";
    deploy.discovery = "peers";
    deploy.discovery_peers = {kControllerIp, kRobotIp};
  }
  const std::string deploy_file = write_deploy_file(dir.file("two_hosts.yaml"), deploy, domain);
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
      const auto prefix = hosts.exec_in(p.controller_host ? Hosts::kController : Hosts::kRobot);
      const std::string log = run_dir + "/" + std::string(p.name) + ".log";
      processes.push_back(std::make_unique<ChildProcess>(
          component_command(p.name, deploy_file, domain, out, prefix), log, log));
    }
    // The plant ends the run; the others stop when they see it STOPPED.
    std::vector<std::optional<ExitStatus>> statuses(placements.size());
    for (std::size_t i = placements.size(); i-- > 0;) {  // the plant first
      statuses[i] = processes[i]->wait_for(i + 1 == placements.size() ? 90s : 15s);
    }
    bool stalled = false;
    for (const Placement& p : placements) {
      stalled = stalled ||
                read_text_file(run_dir + "/" + std::string(p.name) + ".log")
                        .find("DDS Security authentication handshake stalled") != std::string::npos;
    }
    if (stalled && attempt < 3) {
      std::printf("[ RETRY    ] attempt %d: a stalled DDS Security handshake; starting again\n",
                  attempt);
      continue;  // the ChildProcess destructors kill and reap what is left
    }
    report_measurement("start_attempts", attempt, "");
    if (server) {
      EXPECT_FALSE(server->wait_for(std::chrono::milliseconds(0)).has_value())
          << "the discovery server ended during the run:\n"
          << read_text_file(dir.file("discovery_server.log"));
    }
    for (std::size_t i = placements.size(); i-- > 0;) {
      ASSERT_TRUE(statuses[i].has_value())
          << placements[i].name << " did not stop\n"
          << log_of(placements[i].name) << log_of("plant_simulator");
      EXPECT_TRUE(statuses[i]->ok())
          << placements[i].name << ": " << statuses[i]->describe() << "\n"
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

TEST(TwoHosts, LockstepOverUdpAcrossAVethReproducesGpcOffline) {
  run_across_hosts(Mode::kMulticast, "deploy/sim.yaml", 116);
}

TEST(TwoHosts, ThroughADiscoveryServerWithMulticastOffReproducesGpcOffline) {
  run_across_hosts(Mode::kServer, "tests/deploy/small_sim.yaml", 120);
}

TEST(TwoHosts, SecureWithStaticPeersAndMulticastOffReproducesGpcOffline) {
  run_across_hosts(Mode::kPeers, "tests/deploy/small_sim.yaml", 121);
}

// One host: the launcher starts the discovery server the deploy file names (fastdds discovery
// on 127.0.0.1), the components find each other through it, and it is stopped last.
TEST(DiscoveryServer, TheLauncherStartsItAndTheRunReproducesGpcOffline) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("discovery_server");
  ProcessSweeper sweeper(dir.path());
  const std::string source = "tests/deploy/small_sim.yaml";
  const RunOutcome offline = run_offline(source_path(source), dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;
  DeployConfig deploy = load_deploy(source_path(source));
  deploy.transport = "udp";
  deploy.security.enabled = false;
  deploy.discovery = "server";
  deploy.discovery_server = "127.0.0.1:11822";
  LaunchOptions options;
  options.deploy = write_deploy_file(dir.file("server.yaml"), deploy, 122);
  options.out_dir = dir.file("run");
  options.domain = 122;
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  ASSERT_FALSE(run.timed_out) << tail_lines(run.output, 40);
  ASSERT_TRUE(run.status.ok()) << run.status.describe() << "\n" << tail_lines(run.output, 40);
  EXPECT_NE(run.output.find("discovery server (fastdds discovery -i 0) at 127.0.0.1:11822"),
            std::string::npos)
      << tail_lines(run.output, 40);
  const std::string server_log = read_text_file(dir.file("run/discovery_server.log"));
  EXPECT_NE(server_log.find("Server is running"), std::string::npos) << server_log;
  const LogComparison diff = compare_logs(dir.file("offline/log.csv"), dir.file("run/log.csv"), 0);
  report_measurement("log_csv_byte_identical", diff.byte_identical ? "yes" : "no");
  EXPECT_TRUE(diff.byte_identical) << diff.describe();
}

}  // namespace
}  // namespace pgpc::it
