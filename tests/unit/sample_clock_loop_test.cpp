// SampleClockLoop (components/loop) on a fake clock with scripted commands and a recording
// backend: the schedule, the catch-up after a late wake, the command wait, the watchdog rule,
// the safe state, lockstep, and that run() allocates nothing. No DDS, no sockets, no wall clock.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "loop/sample_clock_loop.hpp"
#include "loop/simulated_drives.hpp"
#include "malloc_counter.hpp"
#include "sim/plant_config.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

using loop::DriveMode;
using loop::LoopOutcome;
using loop::LoopPorts;

constexpr std::int64_t kTs = 10'000'000;  // 10 ms
constexpr int kM = 4;
constexpr std::uint64_t kK = 20;

/// Time moves only when the loop sleeps or waits. late_at[k]: the wake for t_k comes that late.
class FakeClock final : public loop::Clock {
 public:
  std::int64_t now = 1'000'000'000;
  std::array<std::int64_t, kK> late_at{};
  std::uint64_t wakes = 0;
  std::int64_t now_ns() noexcept override { return now; }
  bool sleep_until(std::int64_t t) noexcept override {
    const std::int64_t late = wakes < kK ? late_at[wakes] : 0;
    ++wakes;
    if (t > now) now = t;
    now += late;
    return true;
  }
  bool stop_requested() noexcept override { return false; }
};

/// Command k arrives arrive_after[k] after state k went out (kAbsent: never); skipped_at marks
/// the commands without usable control. Records faults without allocating.
class ScriptedPorts final : public LoopPorts {
 public:
  static constexpr std::int64_t kAbsent = -1;
  explicit ScriptedPorts(FakeClock& clock) : clock_(clock) { arrive_after.fill(kTs / 10); }
  std::array<std::int64_t, kK> arrive_after{};
  std::array<bool, kK> skipped_at{};
  std::array<std::int64_t, kK> published_at{};
  int faults = 0;
  std::array<char, 200> first_fault{};
  std::uint64_t misses = 0;

  void publish_state(std::uint64_t k, const loop::DriveReading&, std::int64_t stamp) override {
    serving_ = k;
    published_at[k] = stamp;
    taken_ = false;
  }
  Wait wait_command(std::int64_t timeout) override {
    const std::int64_t a = arrive_after[serving_];
    if (!taken_ && a != kAbsent && published_at[serving_] + a <= clock_.now + timeout) {
      if (published_at[serving_] + a > clock_.now) clock_.now = published_at[serving_] + a;
      return Wait::kReady;
    }
    clock_.now += timeout;
    return Wait::kTimeout;
  }
  bool take_command(std::uint64_t k, Eigen::Ref<Eigen::VectorXd> torque, bool& skipped) override {
    if (taken_ || k != serving_ || arrive_after[k] == kAbsent) return false;
    taken_ = true;
    torque.setConstant(static_cast<double>(k));
    skipped = skipped_at[k];
    return true;
  }
  void deadline_miss() noexcept override { ++misses; }
  void fault(const char* reason) override {
    if (faults++ == 0) {
      std::size_t i = 0;
      for (; reason[i] != '\0' && i + 1 < first_fault.size(); ++i) first_fault[i] = reason[i];
      first_fault[i] = '\0';
    }
  }

 private:
  FakeClock& clock_;
  std::uint64_t serving_ = 0;
  bool taken_ = false;
};

/// Records how each sample was driven and the torque it got.
class RecordingBackend final : public loop::DriveBackend {
 public:
  explicit RecordingBackend(FakeClock& clock) : clock_(clock) {}
  std::array<DriveMode, kK> mode{};
  std::array<double, kK> torque{};
  std::array<std::int64_t, kK> stepped_at{};
  std::uint64_t overruns_seen = 0;
  std::uint64_t stop_at = kK;  // step() of this sample reports a drive fault

  void on_overrun(std::int64_t) noexcept override { ++overruns_seen; }
  void measure(std::uint64_t k, std::int64_t, loop::DriveReading& out) noexcept override {
    out.q1.setConstant(static_cast<double>(k));
  }
  loop::BackendStatus step(std::uint64_t k, DriveMode m, const Eigen::Ref<const Eigen::VectorXd>& t,
                           std::int64_t) noexcept override {
    mode[k] = m;
    torque[k] = t(0);
    stepped_at[k] = clock_.now;
    return k == stop_at ? loop::BackendStatus::kStop : loop::BackendStatus::kOk;
  }
  const char* safe_action() const noexcept override { return "zero torque"; }

 private:
  FakeClock& clock_;
};

loop::LoopConfig realtime_config(double window = 1.0) {
  loop::LoopConfig c;
  c.samples = kK;
  c.period_ns = kTs;
  c.command_timeout_ns = 5 * kTs;
  c.command_window = window;
  c.start_delay_ns = 2 * kTs;
  return c;
}

loop::LoopConfig lockstep_config() {
  loop::LoopConfig c = realtime_config();
  c.lockstep = true;
  c.lockstep_timeout_ns = 100 * kTs;
  c.poll_ns = kTs;
  return c;
}

TEST(WatchdogRule, TripsAtTheTimeoutInclusiveAndTheWaitEndsAtTheEarlierOfWindowAndTimeout) {
  EXPECT_FALSE(loop::watchdog_expired(1049, 1000, 50));
  EXPECT_TRUE(loop::watchdog_expired(1050, 1000, 50));  // inclusive: at exactly the timeout
  EXPECT_TRUE(loop::watchdog_expired(1051, 1000, 50));
  // min(t_k + window, last + timeout); only the window once tripped.
  EXPECT_EQ(loop::command_wait_end(2000, 10, 1000, 50, false), 1050);
  EXPECT_EQ(loop::command_wait_end(2000, 10, 1995, 50, false), 2010);
  EXPECT_EQ(loop::command_wait_end(2000, 10, 1000, 50, true), 2010);
}

TEST(SampleClockLoop, RealtimeRunsEverySampleOnItsScheduleWithTheCommandsTorque) {
  FakeClock clock;
  ScriptedPorts ports(clock);
  RecordingBackend backend(clock);
  loop::SampleClockLoop l;
  l.configure(realtime_config(), kM, 3);
  const std::int64_t t0 = clock.now + 2 * kTs;
  ASSERT_EQ(l.run(clock, backend, ports), LoopOutcome::kCompleted);
  for (std::uint64_t k = 0; k < kK; ++k) {
    EXPECT_EQ(ports.published_at[k], t0 + static_cast<std::int64_t>(k) * kTs) << k;
    EXPECT_EQ(backend.mode[k], DriveMode::kTorque);
    EXPECT_EQ(backend.torque[k], static_cast<double>(k));
  }
  EXPECT_EQ(l.stats().commands, kK);
  EXPECT_EQ(l.stats().deadline_misses, 0u);
  EXPECT_EQ(l.stats().latency_us.size(), kK);
  EXPECT_DOUBLE_EQ(l.stats().latency_us[0], 1000.0);  // Ts / 10 = 1 ms after the state
  EXPECT_EQ(ports.faults, 0);
}

TEST(SampleClockLoop, LateCommandIsADeadlineMissAndTheLastTorqueIsHeld) {
  FakeClock clock;
  ScriptedPorts ports(clock);
  RecordingBackend backend(clock);
  ports.arrive_after[5] = ScriptedPorts::kAbsent;
  ports.arrive_after[6] = 2 * kTs;  // after the window of sample 6
  loop::SampleClockLoop l;
  l.configure(realtime_config(0.8), kM, 3);
  ASSERT_EQ(l.run(clock, backend, ports), LoopOutcome::kCompleted);
  EXPECT_EQ(backend.torque[5], 4.0);
  EXPECT_EQ(backend.torque[6], 4.0);
  EXPECT_EQ(backend.torque[7], 7.0);
  EXPECT_EQ(l.stats().deadline_misses, 2u);
  EXPECT_EQ(ports.misses, 2u);
  // The window of the bridge (0.8 Ts): sample 5 steps at t_5 + 0.8 Ts.
  EXPECT_EQ(backend.stepped_at[5], ports.published_at[5] + 8 * kTs / 10);
  EXPECT_FALSE(l.stats().watchdog_tripped);
}

TEST(SampleClockLoop, WatchdogTripsWhenTheTimeoutRunsOutNotAtTheNextSampleBoundary) {
  FakeClock clock;
  ScriptedPorts ports(clock);
  RecordingBackend backend(clock);
  for (std::uint64_t k = 4; k < kK; ++k) ports.arrive_after[k] = ScriptedPorts::kAbsent;
  loop::LoopConfig c = realtime_config();
  c.command_timeout_ns = 25 * kTs / 10;  // 2.5 Ts
  loop::SampleClockLoop l;
  l.configure(c, kM, 3);
  ASSERT_EQ(l.run(clock, backend, ports), LoopOutcome::kCompleted);
  const std::int64_t last = ports.published_at[3] + kTs / 10;  // command 3's arrival
  ASSERT_TRUE(l.stats().watchdog_tripped);
  EXPECT_EQ(l.stats().watchdog_ns, last + c.command_timeout_ns);  // exactly, inclusive
  // Sample 5's wait ends at last + 2.5 Ts = t_5 + 0.6 Ts, before its window (t_5 + Ts).
  EXPECT_EQ(l.stats().watchdog_sample, 5u);
  EXPECT_DOUBLE_EQ(l.stats().watchdog_after_s, 0.025);
  EXPECT_EQ(backend.stepped_at[5], last + c.command_timeout_ns);
  EXPECT_EQ(backend.mode[4], DriveMode::kTorque);
  for (std::uint64_t k = 5; k < kK; ++k) EXPECT_EQ(backend.mode[k], DriveMode::kSafe) << k;
  EXPECT_EQ(ports.faults, 1);
  EXPECT_NE(std::string(ports.first_fault.data()).find("zero torque from sample 5"),
            std::string::npos)
      << ports.first_fault.data();
}

TEST(SampleClockLoop, LateWakeReanchorsTheScheduleAndGivesTheControllerAFreshWindow) {
  FakeClock clock;
  ScriptedPorts ports(clock);
  RecordingBackend backend(clock);
  clock.late_at[8] = 7 * kTs;  // the owner itself stalled for 7 periods (timeout is 5)
  loop::SampleClockLoop l;
  l.configure(realtime_config(), kM, 3);
  ASSERT_EQ(l.run(clock, backend, ports), LoopOutcome::kCompleted);
  EXPECT_EQ(l.stats().overruns, 1u);
  EXPECT_EQ(backend.overruns_seen, 1u);
  EXPECT_FALSE(l.stats().watchdog_tripped);
  EXPECT_EQ(l.stats().deadline_misses, 0u);
  // From the stall on, the schedule runs from the late wake: t_9 = wake(8) + Ts.
  EXPECT_EQ(ports.published_at[9], ports.published_at[8] + kTs);
  EXPECT_EQ(ports.published_at[8], ports.published_at[7] + 8 * kTs);
}

TEST(SampleClockLoop, CommandWithoutUsableControlStartsTheSafeStateToTheEndOfTheRun) {
  for (const bool lockstep : {false, true}) {
    FakeClock clock;
    ScriptedPorts ports(clock);
    RecordingBackend backend(clock);
    ports.skipped_at[7] = true;
    loop::SampleClockLoop l;
    l.configure(lockstep ? lockstep_config() : realtime_config(), kM, 3);
    ASSERT_EQ(l.run(clock, backend, ports), LoopOutcome::kCompleted);
    EXPECT_TRUE(l.stats().safe_state);
    EXPECT_EQ(l.stats().safe_state_sample, 7u);
    EXPECT_EQ(backend.mode[6], DriveMode::kTorque);
    for (std::uint64_t k = 7; k < kK; ++k) EXPECT_EQ(backend.mode[k], DriveMode::kSafe) << k;
    EXPECT_EQ(ports.faults, 1);
  }
}

TEST(SampleClockLoop, LockstepWaitsForEveryCommandAndGivesUpAfterItsTimeout) {
  FakeClock clock;
  ScriptedPorts ports(clock);
  RecordingBackend backend(clock);
  ports.arrive_after[3] = 50 * kTs;  // slow, within the 100 Ts lockstep timeout
  ports.arrive_after[9] = ScriptedPorts::kAbsent;
  loop::SampleClockLoop l;
  l.configure(lockstep_config(), kM, 3);
  EXPECT_EQ(l.run(clock, backend, ports), LoopOutcome::kLockstepTimeout);
  EXPECT_EQ(l.stats().last_sample, 9u);
  EXPECT_EQ(backend.torque[3], 3.0);  // waited for, never held
  EXPECT_EQ(l.stats().deadline_misses, 0u);
  EXPECT_FALSE(l.stats().watchdog_tripped);  // no watchdog in lockstep
}

TEST(SampleClockLoop, BackendThatReportsADriveFaultEndsTheRun) {
  FakeClock clock;
  ScriptedPorts ports(clock);
  RecordingBackend backend(clock);
  backend.stop_at = 4;
  loop::SampleClockLoop l;
  l.configure(realtime_config(), kM, 3);
  EXPECT_EQ(l.run(clock, backend, ports), LoopOutcome::kBackendStopped);
  EXPECT_EQ(l.stats().last_sample, 4u);
}

TEST(SampleClockLoop, BadConfigurationsAreRefused) {
  loop::SampleClockLoop l;
  loop::LoopConfig c = realtime_config();
  c.command_window = 1.5;
  EXPECT_THROW(l.configure(c, kM, 3), std::invalid_argument);
  c = realtime_config();
  c.command_timeout_ns = 0;
  EXPECT_THROW(l.configure(c, kM, 3), std::invalid_argument);
  EXPECT_THROW(l.configure(realtime_config(), 0, 3), std::invalid_argument);
}

TEST(SampleClockLoop, RunAllocatesNothingInEitherModeOverTheSimulatedDrives) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  const RobotModel model = test::load_shipped_robot("planar_4rrr_small");
  const PlantConfig plant =
      load_plant_config(std::string(PGPC_SOURCE_DIR) + "/config/plants/with_drives_small.yaml");
  for (const bool lockstep : {false, true}) {
    FakeClock clock;
    ScriptedPorts ports(clock);
    ports.arrive_after[12] = ScriptedPorts::kAbsent;  // a miss (realtime) / a timeout (lockstep)
    ports.skipped_at[15] = true;                      // and the safe state (realtime)
    loop::SimulatedDrives drives;
    drives.configure(model, plant, 0.01, test::test_pose(model, 0.0, 0.0, 0.0));
    loop::SampleClockLoop l;
    l.configure(lockstep ? lockstep_config() : realtime_config(), model.arm_count(),
                static_cast<int>(drives.plant().true_pose().size()));
    std::size_t allocations = 0;
    {
      test::MallocCounter counter;
      l.run(clock, drives, ports);
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0u) << (lockstep ? "lockstep" : "realtime");
    EXPECT_GE(drives.plant().sample(), 12u);
  }
}

}  // namespace
}  // namespace pgpc
