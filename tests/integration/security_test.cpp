// Only the stack can command the robot (issue 12, DDS Security on by default): lockstep runs of
// the real stack (deploy/launch, tests/deploy/small_sim.yaml, security on) with intruders on the
// same domain, in this test process:
//   - a participant without a certificate, publishing large DriveCommands for every sample
//     number and a forged STOPPED in the plant's name (its partition and the default one);
//   - a participant with a valid identity from the deployment's identity CA and permissions
//     signed by the deployment's permissions CA that allow no drive_command: Fast DDS refuses it
//     the writer (and the plant's status partition) locally;
//   - the same identity with permissions it signed itself (its own permissions CA, which
//     allow everything): it gets its writers, but the stack's participants refuse its
//     permissions, so they match nothing.
// The run must complete with every process exiting 0 and log.csv byte-identical to gpc_offline's.
// And a secure run over UDP captured off the wire (a packet socket; needs CAP_NET_RAW): no
// published torque's IEEE-754 bytes and no topic type name appear in any datagram of the run's
// ports. Domains 200-203.
//
// Figures ([ MEASURED ] lines): attempts = samples the intruder wrote (or tried to); matched =
// the most readers its writers ever matched; applied = rows of log.csv that differ from
// gpc_offline's (a command applied would change every row after it); crashed = processes that
// did not exit 0; lost = rows missing or out of order.

#include <arpa/inet.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "dds/participant.hpp"
#include "dds/status_publisher.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "log_compare.hpp"
#include "rtps_attack.hpp"
#include "run/run_log.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

using namespace std::chrono_literals;

/// Runs /bin/sh -c `script`; true on exit 0.
bool shell(const std::string& script) { return std::system(script.c_str()) == 0; }

/// A permissions document for CN=<name>,O=pgpc: subscribe to every topic, publish pgpc/status in
/// the partition of its own name, and (publish_everything) publish any topic in any partition.
std::string permissions_xml(const std::string& name, bool publish_everything) {
  std::ostringstream x;
  x << R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")"
    << name << R"(">
      <subject_name>CN=)"
    << name << R"(,O=pgpc</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
)";
  if (publish_everything) {
    x << "        <publish><topics><topic>*</topic></topics>"
         "<partitions><partition>*</partition><partition></partition></partitions></publish>\n";
  }
  x << "        <publish><topics><topic>pgpc/status</topic></topics><partitions><partition>" << name
    << "</partition></partitions></publish>\n"
    << "        <subscribe><topics><topic>*</topic></topics>"
       "<partitions><partition>*</partition><partition></partition></partitions></subscribe>\n"
    << R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return x.str();
}

/// An intruder's files in `dir`: a certificate CN=<name>,O=pgpc from the deployment's identity
/// CA (in `deployment`), and permissions signed by the deployment's permissions CA (own_ca
/// false) or by a permissions CA of its own (own_ca true; then the governance is a copy signed
/// by that CA too, as its participant needs one its CA signed). Returns its SecurityFiles.
dds::SecurityFiles make_intruder(const std::string& deployment, const std::string& dir,
                                 const std::string& name, bool own_ca, bool publish_everything) {
  std::filesystem::create_directories(dir);
  write_text_file(dir + "/" + name + ".permissions.xml", permissions_xml(name, publish_everything));
  const std::string ca = own_ca ? dir + "/rogue_ca" : deployment + "/permissions_ca";
  std::ostringstream s;
  s << "set -e; cd '" << dir << "'; exec >>openssl.log 2>&1\n"
    << "openssl ecparam -name prime256v1 -genkey -noout -out " << name << ".key.pem\n"
    << "openssl req -new -key " << name << ".key.pem -out " << name
    << ".csr -subj /O=pgpc/CN=" << name << "\n"
    << "openssl x509 -req -in " << name << ".csr -CA '" << deployment
    << "/identity_ca.cert.pem' -CAkey '" << deployment << "/identity_ca.key.pem' -CAserial " << name
    << ".srl -CAcreateserial -out " << name << ".cert.pem -days 2\n";
  if (own_ca) {
    s << "openssl ecparam -name prime256v1 -genkey -noout -out rogue_ca.key.pem\n"
      << "openssl req -x509 -new -key rogue_ca.key.pem -out rogue_ca.cert.pem -days 2 "
         "-subj '/O=pgpc/CN=pgpc permissions CA'\n"
      << "openssl smime -verify -noverify -in '" << deployment
      << "/governance.p7s' -text -out governance.xml\n"
      << "openssl smime -sign -in governance.xml -text -out governance.p7s -signer "
         "rogue_ca.cert.pem -inkey rogue_ca.key.pem\n";
  }
  s << "openssl smime -sign -in " << name << ".permissions.xml -text -out " << name
    << ".permissions.p7s -signer '" << ca << ".cert.pem' -inkey '" << ca << ".key.pem'\n";
  if (!shell(s.str())) throw std::runtime_error("openssl failed: see " + dir + "/openssl.log");
  dds::SecurityFiles f = dds::security_files(dir, name);
  f.identity_ca = deployment + "/identity_ca.cert.pem";
  f.permissions_ca = ca + ".cert.pem";
  f.governance = own_ca ? dir + "/governance.p7s" : deployment + "/governance.p7s";
  return f;
}

dds::ParticipantOptions intruder_options(int domain, const std::string& name,
                                         std::optional<dds::SecurityFiles> security) {
  dds::ParticipantOptions o;
  o.domain_id = static_cast<std::uint32_t>(domain);
  o.qos_file = PGPC_QOS_FILE;
  o.transport = dds::Transport::kShm;
  o.name = name;
  o.security = std::move(security);
  return o;
}

/// An intruder on the run's domain: a drive_command writer sending large torques for sample
/// numbers 0, 1, 2, ... (again from 0 past the run's length, so every sample gets some), and
/// forged STOPPED statuses in the plant's name, from its own thread.
class Intruder {
 public:
  /// Whatever Fast DDS refuses it (the writer, the plant's status partition) is counted, not
  /// thrown.
  Intruder(dds::ParticipantOptions options, std::uint64_t samples)
      : participant_(std::move(options)), samples_(samples) {
    try {
      commands_.emplace(participant_);
    } catch (const std::exception& e) {
      refused_ += 1;
      refusals_ += std::string(e.what()) + "\n";
    }
    for (const char* partition : {"plant_simulator", ""}) {
      try {
        forged_.push_back(std::make_unique<dds::Writer<ComponentStatus>>(
            participant_, dds::TopicTraits<ComponentStatus>::kWriterProfile, partition));
      } catch (const std::exception& e) {
        refused_ += 1;
        refusals_ += std::string(e.what()) + "\n";
      }
    }
    thread_ = std::thread([this] { attack(); });
  }
  ~Intruder() { stop(); }
  Intruder(const Intruder&) = delete;
  Intruder& operator=(const Intruder&) = delete;

  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  /// Commands written, or tried where the writer was refused (one a sample number).
  std::uint64_t attempts() const { return attempts_; }
  std::size_t max_matched() const { return max_matched_; }
  int refused() const { return refused_; }
  const std::string& refusals() const { return refusals_; }

 private:
  void attack() {
    DriveCommand command = dds::make_sample<DriveCommand>();
    ComponentStatus stopped;
    stopped.name("plant_simulator");
    stopped.state(STATE_STOPPED);
    std::uint64_t k = 0;
    while (!stop_) {
      command.sample(k);
      dds::torque(command).assign(4, 0.5);  // ten times the run's largest torque
      command.allocation_status(0);
      ++attempts_;
      if (commands_) {
        commands_->write(command);
        max_matched_ = std::max<std::size_t>(max_matched_.load(), commands_->matched());
      }
      if (k % 50 == 0) {
        for (auto& w : forged_) {
          w->write(stopped);
          max_matched_ = std::max<std::size_t>(max_matched_.load(), w->matched());
        }
      }
      k = (k + 1) % samples_;
      std::this_thread::sleep_for(2ms);
    }
  }

  dds::Participant participant_;
  std::uint64_t samples_;
  std::optional<dds::Writer<DriveCommand>> commands_;
  std::vector<std::unique_ptr<dds::Writer<ComponentStatus>>> forged_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> attempts_{0};
  std::atomic<std::size_t> max_matched_{0};
  int refused_ = 0;
  std::string refusals_;
  std::thread thread_;
};

/// Lines of two text files that differ (and lines only one has).
std::size_t differing_lines(const std::string& a, const std::string& b) {
  std::ifstream fa(a), fb(b);
  std::string la, lb;
  std::size_t differ = 0;
  for (;;) {
    const bool ga = static_cast<bool>(std::getline(fa, la));
    const bool gb = static_cast<bool>(std::getline(fb, lb));
    if (!ga && !gb) break;
    if (ga != gb || la != lb) ++differ;
  }
  return differ;
}

/// The figures of a run: crashed processes and the log against gpc_offline's. Returns applied.
std::size_t judge_run(const RunOutcome& run, const TempDir& dir) {
  EXPECT_FALSE(run.timed_out) << tail_lines(run.output, 40);
  EXPECT_TRUE(run.status.ok()) << "deploy/launch: " << run.status.describe() << "\n"
                               << tail_lines(run.output, 40);
  const YAML::Node run_json = load_json(dir.file("run/run.json"));
  EXPECT_TRUE(run_json) << "no run.json\n" << tail_lines(run.output, 40);
  int crashed = 0;
  for (const std::string& name : sim_component_names()) {
    const YAML::Node code = run_json ? run_json["exit_codes"][name] : YAML::Node();
    const bool clean = code && code.as<int>(-1) == 0;
    EXPECT_TRUE(clean) << name << " exit code " << (code ? code.as<std::string>("?") : "none");
    crashed += clean ? 0 : 1;
  }
  if (run_json) {
    EXPECT_TRUE(run_json["security"].as<bool>(false)) << "the run was not secure";
  }
  report_measurement("crashed", crashed, "processes");
  const std::string log = dir.file("run/log.csv");
  const LogComparison diff = compare_logs(dir.file("offline/log.csv"), log, 1e-9);
  const double lost = static_cast<double>(diff.rows_reference -
                                          std::min(diff.rows_reference, diff.rows_candidate)) +
                      static_cast<double>(diff.k_mismatches);
  const std::size_t applied = differing_lines(dir.file("offline/log.csv"), log);
  report_measurement("applied", static_cast<double>(applied), "log rows changed");
  report_measurement("lost", lost, "samples");
  report_measurement("log_csv_byte_identical", diff.byte_identical ? "yes" : "no");
  EXPECT_TRUE(diff.byte_identical) << diff.describe();
  return applied;
}

DeployConfig secure_small_sim() {
  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  EXPECT_TRUE(deploy.security.enabled);
  EXPECT_EQ(deploy.timing, TimingMode::kLockstep);
  return deploy;
}

LaunchOptions launch_options(const TempDir& dir, const DeployConfig& deploy, int domain) {
  LaunchOptions options;
  options.deploy = write_deploy_file(dir.file("deploy.yaml"), deploy, domain);  // makes the files
  options.out_dir = dir.file("run");
  options.domain = domain;
  options.launcher_timeout_s = 60;
  options.wait = 90s;
  return options;
}

TEST(Security, AParticipantWithoutACertificateMatchesNothingAndIsNeverApplied) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  constexpr int kDomain = 200;
  TempDir dir("security_no_certificate");
  ProcessSweeper sweeper(dir.path());
  const DeployConfig deploy = secure_small_sim();
  const LaunchOptions options = launch_options(dir, deploy, kDomain);
  const RunOutcome offline = run_offline(options.deploy, dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;
  const std::uint64_t samples = read_log_csv(dir.file("offline/log.csv")).size();

  Intruder intruder(intruder_options(kDomain, "no_certificate", std::nullopt), samples);
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  intruder.stop();
  report_measurement("launcher_wall_s", run.wall_s, "s");
  report_measurement("attempts", static_cast<double>(intruder.attempts()), "commands");
  report_measurement("matched", static_cast<double>(intruder.max_matched()), "readers");
  EXPECT_EQ(intruder.refused(), 0) << intruder.refusals();  // nothing to refuse it locally
  EXPECT_GT(intruder.attempts(), 100u);
  EXPECT_EQ(intruder.max_matched(), 0u);
  EXPECT_EQ(judge_run(run, dir), 0u);
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

TEST(Security, AValidIdentityWithoutPermissionToCommandIsRefused) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  constexpr int kDomain = 201;
  TempDir dir("security_no_permission");
  ProcessSweeper sweeper(dir.path());
  const DeployConfig deploy = secure_small_sim();
  const LaunchOptions options = launch_options(dir, deploy, kDomain);
  const RunOutcome offline = run_offline(options.deploy, dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;
  const std::uint64_t samples = read_log_csv(dir.file("offline/log.csv")).size();

  // Signed by the deployment's permissions CA, but allowing no drive_command.
  const dds::SecurityFiles limited =
      make_intruder(deploy.security.dir, dir.file("limited"), "limited", false, false);
  // Permissions it signed itself, allowing everything.
  const dds::SecurityFiles forger =
      make_intruder(deploy.security.dir, dir.file("forger"), "forger", true, true);
  Intruder limited_intruder(intruder_options(kDomain, "limited", limited), samples);
  Intruder forging_intruder(intruder_options(kDomain, "forger", forger), samples);
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  limited_intruder.stop();
  forging_intruder.stop();

  report_measurement("launcher_wall_s", run.wall_s, "s");
  report_measurement("limited_attempts", static_cast<double>(limited_intruder.attempts()),
                     "commands");
  report_measurement("limited_refused_locally", limited_intruder.refused(), "writers");
  report_measurement("limited_matched", static_cast<double>(limited_intruder.max_matched()),
                     "readers");
  report_measurement("forger_attempts", static_cast<double>(forging_intruder.attempts()),
                     "commands");
  report_measurement("forger_refused_locally", forging_intruder.refused(), "writers");
  report_measurement("forger_matched", static_cast<double>(forging_intruder.max_matched()),
                     "readers");
  // drive_command and the plant's status partition refused; the default partition's status is
  // not in its permissions either.
  EXPECT_EQ(limited_intruder.refused(), 3) << limited_intruder.refusals();
  EXPECT_EQ(forging_intruder.refused(), 0) << forging_intruder.refusals();
  EXPECT_GT(forging_intruder.attempts(), 100u);
  EXPECT_EQ(forging_intruder.max_matched(), 0u);
  EXPECT_EQ(judge_run(run, dir), 0u);
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

/// Every UDP payload to or from ports [first, last] seen on any interface while running.
class WireCapture {
 public:
  WireCapture(int first_port, int last_port) : first_(first_port), last_(last_port) {
    fd_ = ::socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_IP));
    if (fd_ < 0) {
      error_ = std::string("packet socket: ") + std::strerror(errno) + " (needs CAP_NET_RAW)";
      return;
    }
    timeval timeout{0, 100000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    thread_ = std::thread([this] { capture(); });
  }
  ~WireCapture() {
    stop();
    if (fd_ >= 0) ::close(fd_);
  }
  WireCapture(const WireCapture&) = delete;
  WireCapture& operator=(const WireCapture&) = delete;

  const std::string& error() const { return error_; }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  /// After stop().
  const std::vector<std::vector<std::uint8_t>>& payloads() const { return payloads_; }

 private:
  void capture() {
    std::vector<std::uint8_t> packet(70000);
    while (!stop_) {
      const ssize_t n = ::recv(fd_, packet.data(), packet.size(), 0);
      if (n < 28) continue;
      const std::size_t size = static_cast<std::size_t>(n);
      const std::size_t ihl = std::size_t{packet[0] & 0x0fu} * 4;
      if ((packet[0] >> 4) != 4 || packet[9] != IPPROTO_UDP || size < ihl + 8) continue;
      const int source = packet[ihl] << 8 | packet[ihl + 1];
      const int destination = packet[ihl + 2] << 8 | packet[ihl + 3];
      const auto ours = [this](int port) { return port >= first_ && port <= last_; };
      if (!ours(source) && !ours(destination)) continue;
      payloads_.emplace_back(packet.begin() + static_cast<std::ptrdiff_t>(ihl + 8),
                             packet.begin() + static_cast<std::ptrdiff_t>(size));
    }
  }

  int first_, last_;
  int fd_ = -1;
  std::string error_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::vector<std::vector<std::uint8_t>> payloads_;
};

/// Datagrams that hold `needle`.
std::size_t datagrams_holding(const std::vector<std::vector<std::uint8_t>>& payloads,
                              const std::vector<std::uint8_t>& needle) {
  std::size_t found = 0;
  for (const auto& p : payloads) {
    if (std::search(p.begin(), p.end(), needle.begin(), needle.end()) != p.end()) ++found;
  }
  return found;
}

std::vector<std::uint8_t> bytes_of(const std::string& text) { return {text.begin(), text.end()}; }

std::vector<std::uint8_t> bytes_of(double value) {
  std::vector<std::uint8_t> b(sizeof value);
  std::memcpy(b.data(), &value, sizeof value);  // CDR little endian, as this host
  return b;
}

TEST(Security, NothingReadableOnTheWireOfASecureUdpRun) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  constexpr int kDomain = 202;
  TempDir dir("security_wire");
  ProcessSweeper sweeper(dir.path());
  DeployConfig deploy = secure_small_sim();
  deploy.transport = "udp";  // data sharing and SHM off: everything goes over the wire
  const LaunchOptions options = launch_options(dir, deploy, kDomain);
  const RunOutcome offline = run_offline(options.deploy, dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;

  // Fast DDS's ports of the domain: 7400 + 250 d .. + 249 (PB 7400, DG 250).
  WireCapture capture(7400 + 250 * kDomain, 7400 + 250 * kDomain + 249);
  if (!capture.error().empty()) GTEST_SKIP() << capture.error();
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  capture.stop();
  judge_run(run, dir);

  const auto& payloads = capture.payloads();
  std::size_t bytes = 0;
  for (const auto& p : payloads) bytes += p.size();
  report_measurement("captured", static_cast<double>(payloads.size()), "datagrams");
  report_measurement("captured_bytes", static_cast<double>(bytes), "bytes");
  // The capture works: SPDP announcements (never protected) carry the participants' names.
  EXPECT_GT(datagrams_holding(payloads, bytes_of("drive_allocator")), 0u)
      << "the capture saw no announcement of the allocator: it proves nothing";

  // Every distinct non-zero torque of the run, as the 8 bytes a DriveCommand payload holds.
  std::vector<double> torques;
  for (const LogRow& row : read_log_csv(dir.file("offline/log.csv"))) {
    for (Eigen::Index i = 0; i < row.torque.size(); ++i) {
      if (row.torque(i) != 0.0) torques.push_back(row.torque(i));
    }
  }
  std::sort(torques.begin(), torques.end());
  torques.erase(std::unique(torques.begin(), torques.end()), torques.end());
  ASSERT_GT(torques.size(), 100u);
  std::size_t torque_hits = 0;
  for (const double t : torques) torque_hits += datagrams_holding(payloads, bytes_of(t));
  report_measurement("torques_searched", static_cast<double>(torques.size()), "values");
  report_measurement("torques_in_clear", static_cast<double>(torque_hits), "datagrams");
  EXPECT_EQ(torque_hits, 0u);
  for (const char* type :
       {"DriveCommand", "DriveState", "GeneralizedForce", "ReferenceWindow", "ComponentStatus"}) {
    const std::size_t hits = datagrams_holding(payloads, bytes_of(type));
    report_measurement(std::string("type_name_in_clear_") + type, static_cast<double>(hits),
                       "datagrams");
    EXPECT_EQ(hits, 0u) << type;
  }
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

TEST(Security, AMissingCertificateStopsTheComponentNamingTheFile) {
  ASSERT_TRUE(have_binary("plant_simulator")) << "not built";
  constexpr int kDomain = 203;
  TempDir dir("security_missing");
  DeployConfig deploy = secure_small_sim();
  deploy.security.dir = dir.file("empty");
  std::filesystem::create_directories(deploy.security.dir);
  const std::string deploy_file = dir.file("deploy.yaml");
  std::string yaml;
  {
    // write_deploy_file would make the files: write it with security off, then point it at an
    // empty directory.
    DeployConfig insecure = deploy;
    insecure.security.enabled = false;
    write_deploy_file(deploy_file, insecure, kDomain);
    yaml = read_text_file(deploy_file);
    const std::string off = "security: {enabled: false}";
    yaml.replace(yaml.find(off), off.size(), "security: {dir: \"" + deploy.security.dir + "\"}");
    write_text_file(deploy_file, yaml);
  }
  ChildProcess plant(component_command("plant_simulator", deploy_file, kDomain, dir.file("out")),
                     dir.file("plant.log"), dir.file("plant.log"));
  const auto status = plant.wait_for(20s);
  ASSERT_TRUE(status.has_value()) << "plant_simulator did not stop";
  EXPECT_TRUE(status->exited && status->code == 3) << status->describe();
  const std::string log = read_text_file(dir.file("plant.log"));
  EXPECT_NE(log.find("security.dir"), std::string::npos) << log;
  EXPECT_NE(log.find(deploy.security.dir + "/identity_ca.cert.pem: no such file"),
            std::string::npos)
      << log;
}

}  // namespace
}  // namespace pgpc::it
