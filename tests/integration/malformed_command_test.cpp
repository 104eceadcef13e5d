// Malformed and stale DriveCommands injected on pgpc/drive_command are dropped, counted and
// never reach the plant's integrator.
//
// The plant_simulator runs alone, in lockstep; the test stands in for the rest of the loop: it
// reports READY for the four clock clients on pgpc/status, reads DriveState k and answers with
// gpc_offline's torque for sample k. Fed the same torques, the plant must reproduce gpc_offline's
// true poses exactly. Before the good command of some samples the test injects bad ones (NaN,
// infinity, too few and too many torques, a command for an older sample carrying a torque that
// would move the platform visibly); after each it waits until the plant's dropped counter on
// pgpc/status counts it. After the good command of sample 420 it sends three more at once (NaN,
// empty, and a second valid-looking command for 420 with large torques): none may displace the
// good one (the plant's KEEP_ALL command reader and its first-valid-command rule). Any bad
// command that reached PlantSimulator::step would show in every true pose after it. Security
// off (the test speaks for several components from one participant).

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "dds/clock.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/status_publisher.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "log_compare.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 115;
constexpr double kPoseTolerance_m = 1e-9;

/// A bad command the test sends before the good one of sample k.
struct Injection {
  const char* what;
  bool stale;  ///< for an older sample (counted as stale by the plant too)
  std::function<void(DriveCommand&, std::uint64_t k)> spoil;
};

dds::ParticipantOptions participant_options() {
  dds::ParticipantOptions o;
  o.domain_id = kDomain;
  o.qos_file = PGPC_QOS_FILE;
  o.transport = dds::Transport::kShm;
  o.name = "malformed_command_test";
  return o;
}

TEST(MalformedDriveCommand, IsDroppedCountedAndNeverReachesThePlantIntegrator) {
  ASSERT_TRUE(have_binary("plant_simulator") && have_binary("gpc_offline")) << "not built";
  TempDir dir("malformed_command");
  ProcessSweeper sweeper(dir.path());

  const RunOutcome offline = run_offline(source_path("deploy/sim.yaml"), dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;
  const std::vector<LogRow> reference = read_log_csv(dir.file("offline/log.csv"));
  ASSERT_GT(reference.size(), 450u);
  const auto m = static_cast<std::size_t>(reference[0].torque.size());

  const double inf = std::numeric_limits<double>::infinity();
  const std::map<std::uint64_t, std::vector<Injection>> plan = {
      {100,
       {{"NaN torque", false,
         [](DriveCommand& c, std::uint64_t) { dds::torque(c)[1] = std::nan(""); }}}},
      {200,
       {{"one torque too few", false,
         [](DriveCommand& c, std::uint64_t) { dds::torque(c).pop_back(); }},
        {"one torque too many", false,
         [](DriveCommand& c, std::uint64_t) { dds::torque(c).push_back(0.0); }}}},
      {300,
       {{"command for an older sample", true,
         [](DriveCommand& c, std::uint64_t k) {
           c.sample(k - 1);
           for (double& t : dds::torque(c)) t = 0.5;  // ten times the run's largest torque
         }}}},
      {400,
       {{"infinite torque", false,
         [inf](DriveCommand& c, std::uint64_t) { dds::torque(c)[0] = -inf; }},
        {"empty torque", false, [](DriveCommand& c, std::uint64_t) { dds::torque(c).clear(); }}}},
  };
  // Sent right after the good command of sample k, all at once (no waiting between them): a
  // dropped command must never displace the genuine one of its sample (issue 12, point 3). The
  // plant's command reader keeps every unread command (KEEP_ALL) and applies the first valid one
  // for the sample, so a later copy for k with other torques is a duplicate, dropped.
  const std::map<std::uint64_t, std::vector<Injection>> after_plan = {
      {420,
       {{"NaN torque after the good one", false,
         [](DriveCommand& c, std::uint64_t) { dds::torque(c)[0] = std::nan(""); }},
        {"second command for the sample", false,
         [](DriveCommand& c, std::uint64_t) {
           for (double& t : dds::torque(c)) t = 0.5;
         }},
        {"empty torque after the good one", false,
         [](DriveCommand& c, std::uint64_t) { dds::torque(c).clear(); }}}},
  };
  std::uint64_t planned = 0, planned_stale = 0;
  for (const auto* p : {&plan, &after_plan}) {
    for (const auto& [k, injections] : *p) {
      for (const Injection& injection : injections) {
        ++planned;
        planned_stale += injection.stale ? 1 : 0;
      }
    }
  }

  DeployConfig deploy = load_deploy(source_path("deploy/sim.yaml"));
  ASSERT_EQ(deploy.timing, TimingMode::kLockstep);
  // The test's one participant stands in for four components and the allocator at once, which
  // DDS Security's per-component identities forbid (each status partition is one identity's):
  // this test is of validation and history design, so it runs with security off.
  deploy.security.enabled = false;
  const std::string deploy_file = write_deploy_file(dir.file("lockstep.yaml"), deploy, kDomain);

  dds::Participant participant(participant_options());
  // The plant waits for three DriveState readers (planner, controller, recorder).
  dds::Reader<DriveState> states(participant);
  dds::Reader<DriveState> second_state_reader(participant);
  dds::Reader<DriveState> third_state_reader(participant);
  dds::Writer<DriveCommand> commands(participant);
  dds::Reader<ComponentStatus> statuses(participant,
                                        dds::TopicTraits<ComponentStatus>::kReaderProfile, "*");
  std::vector<std::unique_ptr<dds::StatusPublisher>> stand_ins;
  for (const char* name : {"trajectory_planner", "gpc_controller", "drive_allocator", "recorder"}) {
    stand_ins.push_back(std::make_unique<dds::StatusPublisher>(participant, name));
  }

  ChildProcess plant(component_command("plant_simulator", deploy_file, kDomain, dir.file("run")),
                     dir.file("plant_simulator.log"), dir.file("plant_simulator.log"));
  const auto plant_log = [&] {
    return tail_lines(read_text_file(dir.file("plant_simulator.log")), 20);
  };
  ASSERT_TRUE(commands.wait_for_matched(1, 30000ms)) << "the plant's command reader never matched\n"
                                                     << plant_log();
  ASSERT_TRUE(states.wait_for_matched(1, 30000ms)) << plant_log();
  for (auto& stand_in : stand_ins) stand_in->set_state(STATE_READY);

  // The plant's dropped counter as it reports it on pgpc/status (heartbeat 1 s).
  ComponentStatus status = dds::make_sample<ComponentStatus>();
  std::uint64_t plant_dropped = 0;
  const auto wait_for_dropped = [&](std::uint64_t expected) {
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (plant_dropped < expected && std::chrono::steady_clock::now() < deadline) {
      statuses.wait(100ms);
      while (statuses.take(status) == dds::TakeResult::kSample) {
        if (status.name().to_string() == "plant_simulator") plant_dropped = status.dropped();
      }
    }
    return plant_dropped;
  };

  DriveState state = dds::make_sample<DriveState>();
  DriveCommand command = dds::make_sample<DriveCommand>();
  std::uint64_t injected = 0;
  double max_pose_diff = 0.0;
  std::size_t first_bad_row = reference.size();
  for (std::uint64_t k = 0; k < reference.size(); ++k) {
    const LogRow& row = reference[k];
    bool got = false;
    const auto deadline = std::chrono::steady_clock::now() + 15s;
    while (!got && std::chrono::steady_clock::now() < deadline && !plant.wait_for(0ms)) {
      if (states.take(state) == dds::TakeResult::kSample) {
        got = true;
      } else {
        states.wait(100ms);
      }
    }
    ASSERT_TRUE(got) << "no DriveState " << k << " (plant "
                     << (plant.status() ? plant.status()->describe() : "running") << ")\n"
                     << plant_log();
    ASSERT_EQ(state.sample(), k);
    const Eigen::VectorXd true_pose = Eigen::Map<const Eigen::VectorXd>(
        dds::true_pose(state).data(), static_cast<Eigen::Index>(dds::true_pose(state).size()));
    const double diff = max_abs_difference(true_pose, row.true_pose);
    if (!(diff <= kPoseTolerance_m) && first_bad_row == reference.size()) first_bad_row = k;
    max_pose_diff = std::max(max_pose_diff, diff);

    const auto fill_good = [&] {
      command.sample(k);
      command.state_stamp_ns(state.stamp_ns());
      command.stamp_ns(dds::monotonic_ns());
      dds::torque(command).assign(row.torque.data(), row.torque.data() + row.torque.size());
      dds::fm(command).assign(row.FM.data(), row.FM.data() + row.FM.size());
      command.allocation_status(0);
    };
    if (const auto it = plan.find(k); it != plan.end()) {
      for (const Injection& injection : it->second) {
        fill_good();
        injection.spoil(command, k);
        ASSERT_TRUE(commands.write(command)) << injection.what;
        ++injected;
        EXPECT_EQ(wait_for_dropped(injected), injected)
            << "the plant did not count the " << injection.what << " at sample " << k
            << " as dropped within 5 s";
      }
    }
    fill_good();
    ASSERT_EQ(dds::torque(command).size(), m);
    ASSERT_TRUE(commands.write(command));
    if (const auto it = after_plan.find(k); it != after_plan.end()) {
      for (const Injection& injection : it->second) {
        fill_good();
        injection.spoil(command, k);
        ASSERT_TRUE(commands.write(command)) << injection.what;
        ++injected;
      }
      EXPECT_EQ(wait_for_dropped(injected), injected)
          << "the plant did not count the commands sent after the good one of sample " << k
          << " as dropped within 5 s";
    }
  }

  const auto plant_exit = plant.wait_for(15s);
  ASSERT_TRUE(plant_exit.has_value()) << "the plant did not stop after the last sample\n"
                                      << plant_log();
  EXPECT_TRUE(plant_exit->ok()) << "plant_simulator: " << plant_exit->describe() << "\n"
                                << plant_log();

  report_measurement("injected", static_cast<double>(injected), "");
  report_measurement("plant_dropped_on_status", static_cast<double>(plant_dropped), "");
  report_measurement("max_true_pose_diff_vs_offline", max_pose_diff, "m");
  EXPECT_EQ(injected, planned);
  EXPECT_LE(max_pose_diff, kPoseTolerance_m)
      << "the true pose left gpc_offline's from sample " << first_bad_row
      << ": an injected command reached the integrator";

  const YAML::Node stats = load_json(dir.file("run/plant_simulator.json"));
  ASSERT_TRUE(stats) << "no run/plant_simulator.json";
  const auto dropped = number_at(stats, "dropped");
  const auto stale = number_at(stats, "stale_commands");
  ASSERT_TRUE(dropped.has_value()) << "plant_simulator.json has no dropped";
  report_measurement("plant_dropped_in_stats", *dropped, "");
  EXPECT_EQ(static_cast<std::uint64_t>(*dropped), planned);
  if (stale) {
    // A command sent after the good one is stale if the plant had moved on already.
    std::uint64_t sent_after = 0;
    for (const auto& [k, injections] : after_plan) sent_after += injections.size();
    EXPECT_GE(static_cast<std::uint64_t>(*stale), planned_stale);
    EXPECT_LE(static_cast<std::uint64_t>(*stale), planned_stale + sent_after);
  } else {
    ADD_FAILURE() << "plant_simulator.json has no stale_commands";
  }
  if (const auto samples = number_at(stats, "samples")) {
    EXPECT_EQ(static_cast<std::size_t>(*samples), reference.size());
  }
}

}  // namespace
}  // namespace pgpc::it
