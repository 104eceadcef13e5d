// The default controller on the laboratory robot, the default path with a 3 s dwell appended,
// lockstep:
// - no ringing at the sampling frequency (issue 9): the tracking criterion settles at rest and
//   between the samples; the paper's (9) does not, on the same measure (ideal plant);
// - offset-free action (issue 10): the disturbance observer against a model error and the
//   drives' effects, each run also with the observer off.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "offline_loop.hpp"
#include "test_robots.hpp"
#include "trajectory/trajectory_config.hpp"

namespace pgpc {
namespace {

using test::source_path;

/// A file of this process in the test's temporary folder: the tests of this file run in
/// parallel (ctest -j) and write configs of the same names.
std::string temp_file(const std::string& name) {
  return ::testing::TempDir() + "pgpc_" + std::to_string(::getpid()) + "_" + name;
}

/// What the issue measures from 0.3 s after the reference comes to rest.
struct RestMeasure {
  double max_step_share = 0.0;  ///< max |tau(k) - tau(k-1)| / peak |tau_i| over drives and samples
  long long sign_changes = 0;   ///< beyond the deadband kSignChangeDeadband of each drive's peak
  long long rest_samples = 0;
};

RestMeasure measure_rest(const RunLog& log, double Ts) {
  const auto& rows = log.rows();
  std::size_t rest = 0;  // the first row of the final constant reference
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r].reference != rows[r - 1].reference) rest = r;
  }
  const std::size_t from = rest + static_cast<std::size_t>(std::lround(0.3 / Ts));
  const Eigen::Index m = rows.front().torque.size();
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(m);
  for (const LogRow& row : rows) peak = peak.cwiseMax(row.torque.cwiseAbs());
  RestMeasure out;
  for (std::size_t r = from + 1; r < rows.size(); ++r) {
    ++out.rest_samples;
    for (Eigen::Index i = 0; i < m; ++i) {
      const double a = rows[r - 1].torque(i), b = rows[r].torque(i);
      out.max_step_share = std::max(out.max_step_share, std::abs(b - a) / peak(i));
      const double band = kSignChangeDeadband * peak(i);
      if (std::abs(a) > band && std::abs(b) > band && (a > 0.0) != (b > 0.0)) ++out.sign_changes;
    }
  }
  return out;
}

/// The default path with a 3 s dwell appended, with the controller file `controller` (a path);
/// `plant` the plant entry's config and anything after it.
RunSetup dwell_setup(const std::string& name, const std::string& controller,
                     const std::string& plant = source_path("config/plants/ideal.yaml")) {
  const std::string file = temp_file("ringing_" + name + ".yaml");
  std::ofstream(file) << "name: ringing_" << name << "\nTs: 0.01\ntiming: lockstep\n"
                      << "robot: " << source_path("config/robots/planar_4rrr.yaml") << "\n"
                      << "dds: {domain_id: 0, qos_profiles: "
                      << source_path("deploy/qos/profiles.xml") << "}\n"
                      << "processes:\n"
                      << "  trajectory_planner: {config: "
                      << source_path("config/trajectories/default.yaml") << "}\n"
                      << "  gpc_controller: {config: " << controller << "}\n"
                      << "  drive_allocator: {config: " << controller << "}\n"
                      << "  plant: {component: plant_simulator, config: " << plant << "}\n";
  RunSetup setup = load_run_setup(file);
  TrajectoryConfig path =
      load_trajectory_config(source_path("config/trajectories/default.yaml"), setup.model->dof());
  SegmentConfig dwell;
  dwell.kind = SegmentKind::kDwell;
  dwell.duration = 3.0;
  path.segments.push_back(dwell);
  setup.trajectory =
      std::make_unique<Trajectory>(Trajectory::plan(path, *setup.model, setup.deploy.Ts));
  return setup;
}

/// A controller file: two-step, lambda = 1e-12 (Fig. 3a), the criterion given, antibacklash
/// (Fig. 3b: tau_min 0.5 N m, alternating signs) on or off.
std::string controller_file(const std::string& name, const std::string& criterion,
                            bool antibacklash) {
  const std::string file = temp_file("ringing_ctrl_" + name + ".yaml");
  std::ofstream out(file);
  out << "name: " << name << "\ngpc: {criterion: " << criterion
      << ", design: two_step, solver: square_root, horizon: 10, lambda: 1.0e-12}\n";
  if (antibacklash) {
    out << "allocation: {antibacklash: true, signs: [1, -1, 1, -1], tau_min: 0.5}\n";
  } else {
    out << "allocation: {antibacklash: false}\n";
  }
  return file;
}

struct DwellRun {
  LoopResult result;
  RestMeasure rest;
};

DwellRun dwell_run(const std::string& name, const std::string& controller,
                   const std::string& plant = source_path("config/plants/ideal.yaml")) {
  const RunSetup setup = dwell_setup(name, controller, plant);
  DwellRun run{OfflineLoop(setup).run(), {}};
  run.rest = measure_rest(run.result.log, setup.deploy.Ts);
  return run;
}

void record(const std::string& prefix, const DwellRun& r) {
  ::testing::Test::RecordProperty(prefix + "_max_error_um",
                                  std::to_string(r.result.summary.max_tracking_error_m * 1e6));
  ::testing::Test::RecordProperty(prefix + "_intersample_error_um",
                                  std::to_string(r.result.max_intersample_error_m * 1e6));
  ::testing::Test::RecordProperty(prefix + "_rest_step_share",
                                  std::to_string(r.rest.max_step_share));
  ::testing::Test::RecordProperty(prefix + "_rest_sign_changes",
                                  std::to_string(r.rest.sign_changes));
}

TEST(Ringing, TheDefaultControllerSettlesAtRestAndBetweenTheSamples) {
  const DwellRun tracking = dwell_run("default", source_path("config/controllers/default.yaml"));
  const DwellRun paper = dwell_run("paper", source_path("config/controllers/fig3a.yaml"));
  record("default", tracking);
  record("paper", paper);
  ASSERT_GT(tracking.rest.rest_samples, 250);
  ASSERT_TRUE(tracking.result.summary.passed) << tracking.result.summary.verdict;
  EXPECT_EQ(tracking.result.info.criterion, "tracking");
  EXPECT_LE(tracking.rest.max_step_share, 1e-4);
  EXPECT_EQ(tracking.rest.sign_changes, 0);
  EXPECT_LE(tracking.result.max_intersample_error_m,
            3.0 * tracking.result.summary.max_tracking_error_m);
  EXPECT_LE(tracking.result.summary.max_tracking_error_m,
            2.0 * paper.result.summary.max_tracking_error_m);
  // The same measure on the paper's (9) shows the ringing (about 2e-3 of peak per sample).
  EXPECT_EQ(paper.result.info.criterion, "paper");
  EXPECT_GT(paper.rest.max_step_share, 1e-3);
  EXPECT_GT(paper.rest.sign_changes, 100);
}

TEST(Ringing, WithAntibacklashTheTorquesSettleAroundThePreload) {
  const DwellRun tracking = dwell_run("ab", controller_file("tracking_ab", "tracking", true));
  const DwellRun paper = dwell_run("paper_ab", controller_file("paper_ab", "paper", true));
  record("default_ab", tracking);
  record("paper_ab", paper);
  ASSERT_TRUE(tracking.result.summary.passed) << tracking.result.summary.verdict;
  EXPECT_LE(tracking.rest.max_step_share, 1e-4);
  EXPECT_EQ(tracking.rest.sign_changes, 0);
  EXPECT_EQ(tracking.result.summary.torque_sign_changes, 0);  // the preload keeps every sign
  EXPECT_LE(tracking.result.max_intersample_error_m,
            3.0 * tracking.result.summary.max_tracking_error_m);
  EXPECT_LE(tracking.result.summary.max_tracking_error_m,
            2.0 * paper.result.summary.max_tracking_error_m);
  EXPECT_GT(paper.rest.max_step_share, 1e-3);  // the paper's (9) rings around the preload
}

/// The default controller with the observer off.
std::string without_observer() {
  const std::string file = temp_file("default_no_observer.yaml");
  std::ifstream in(source_path("config/controllers/default.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string on = "observer: {enabled: true, gain: 1.0, force_trend: true}";
  const std::size_t at = text.find(on);
  EXPECT_NE(at, std::string::npos) << "default.yaml no longer says " << on;
  if (at != std::string::npos) text.replace(at, on.size(), "observer: {enabled: false}");
  std::ofstream(file) << text;
  return file;
}

/// config/plants/with_drives.yaml without backlash and, with `encoders` false, without
/// quantisation and noise.
std::string drives_plant(const std::string& name, bool encoders) {
  const std::string file = temp_file("drives_" + name + ".yaml");
  std::ofstream(file)
      << "profile: with_drives\nsubsteps: 40\n"
      << "drives: {rotor_inertia: true, viscous_friction: 0.02, coulomb_friction: 0.3, "
         "coulomb_velocity: 1.0e-2, gear_stiffness: 3.0e5, gear_damping: 5.7, backlash: 0.0}\n"
      << (encoders
              ? "encoder: {counts_per_revolution: 131072, angle_noise: 2.0e-6, "
                "velocity_noise: 1.0e-3, seed: 1}\n"
              : "encoder: {counts_per_revolution: 0, angle_noise: 0.0, velocity_noise: 0.0}\n");
  return file;
}

/// default.yaml with the observer entry `observer` (the text after `observer: `) and the other
/// replacements {from, to}.
std::string default_controller_with(const std::string& file_name, const std::string& observer,
                                    const std::vector<std::pair<std::string, std::string>>& more) {
  const std::string file = temp_file(file_name + ".yaml");
  std::ifstream in(source_path("config/controllers/default.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::pair<std::string, std::string>> replacements = {
      {"observer: {enabled: true, gain: 1.0, force_trend: true}", "observer: " + observer}};
  replacements.insert(replacements.end(), more.begin(), more.end());
  for (const auto& [from, to] : replacements) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << "default.yaml no longer says " << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  std::ofstream(file) << text;
  return file;
}

/// default_controller_with(file_name, observer, more) declaring the gears and the friction of
/// config/plants/with_drives.yaml in its drive model (path_controller.hpp: gear twist, drive
/// friction).
std::string geared_controller_with(const std::string& file_name, const std::string& observer,
                                   const std::vector<std::pair<std::string, std::string>>& more) {
  const std::string file = default_controller_with(file_name, observer, more);
  std::ofstream(file, std::ios::app)
      << "drive_model: {gear_stiffness: 3.0e5, viscous_friction: 0.02, coulomb_friction: 0.3, "
         "coulomb_velocity: 1.0e-2}\n";
  return file;
}

/// The default controller with the observer entry `observer` (the text after `observer: `).
std::string default_with_observer(const std::string& name, const std::string& observer) {
  return default_controller_with("default_observer_" + name, observer, {});
}

TEST(OffsetFree, TheObserverRemovesMostOfAModelErrorTheControllerDoesNotKnow) {
  // Links 20 % heavier and a 0.5 kg payload on the platform, in the plant only.
  const std::string plant = source_path("config/plants/ideal.yaml") +
                            ", model_error: {link_mass_scale: 1.2, payload: {mass: 0.5}}";
  const std::string with = source_path("config/controllers/default.yaml");
  const DwellRun matched = dwell_run("matched", with);
  const DwellRun observed = dwell_run("model_error", with, plant);
  const DwellRun constant = dwell_run("model_error_no_trend",
                                      default_with_observer("no_trend", "{enabled: true}"), plant);
  const DwellRun planned =
      dwell_run("model_error_acceleration_trend",
                default_with_observer("acceleration_trend",
                                      "{enabled: true, gain: 1.0, acceleration_trend: true}"),
                plant);
  const DwellRun blind = dwell_run("model_error_off", without_observer(), plant);
  record("matched", matched);
  record("model_error_observer_on", observed);
  record("model_error_observer_no_trend", constant);
  record("model_error_acceleration_trend", planned);
  record("model_error_observer_off", blind);
  EXPECT_TRUE(observed.result.info.observer);
  EXPECT_FALSE(blind.result.info.observer);
  EXPECT_TRUE(observed.result.summary.passed) << observed.result.summary.verdict;
  // Measured: 0.795 um with the force trend (the default; D_xx = -0.1667), 2.58 um with the
  // acceleration trend instead, 7.8 um without a trend, 57.7 um with the observer off; matched
  // 0.611 um. The force the model lacks is an inertia error, proportional to the plant's
  // acceleration: a constant-force estimate lags it by a sample, and the planned acceleration
  // misses the law's own corrections (at the start from rest its first move is half the plan's).
  // The target, 2x the matched run, is met (1.30x).
  EXPECT_LE(observed.result.summary.max_tracking_error_m,
            2.0 * matched.result.summary.max_tracking_error_m);
  EXPECT_LE(observed.result.summary.max_tracking_error_m,
            0.5 * planned.result.summary.max_tracking_error_m);
  EXPECT_LE(planned.result.summary.max_tracking_error_m,
            0.5 * constant.result.summary.max_tracking_error_m);
  EXPECT_LE(constant.result.summary.max_tracking_error_m,
            0.2 * blind.result.summary.max_tracking_error_m);
  // The trend adds nothing at rest (the planned acceleration does not change there).
  EXPECT_EQ(observed.rest.sign_changes, 0);
  EXPECT_LE(observed.rest.max_step_share, 1e-4);
}

TEST(OffsetFree, OnTheDrivesPlantWithoutBacklashTheErrorStaysNearTheEstimateError) {
  const std::string with = source_path("config/controllers/default.yaml");
  const DwellRun ideal = dwell_run("drives_ideal", with);  // the reference run
  record("drives_ideal", ideal);
  // Encoder effects off: what is left of the estimate error is the gears' twist (motor-side
  // encoders), which no estimate from them can see.
  const DwellRun clean = dwell_run("drives_clean", with, drives_plant("clean", false));
  const DwellRun clean_off =
      dwell_run("drives_clean_off", without_observer(), drives_plant("clean", false));
  const DwellRun noisy = dwell_run("drives_noisy", with, drives_plant("noisy", true));
  const std::string geared =
      geared_controller_with("geared", "{enabled: true, gain: 1.0, force_trend: true}", {});
  const DwellRun geared_clean =
      dwell_run("drives_geared_clean", geared, drives_plant("clean", false));
  const DwellRun geared_noisy =
      dwell_run("drives_geared_noisy", geared, drives_plant("noisy", true));
  // The same drive model with the Kalman form (the encoders' velocity noise declared).
  const DwellRun geared_kalman = dwell_run(
      "drives_geared_kalman",
      geared_controller_with(
          "geared_kalman", "{enabled: true, velocity_noise: 1.0e-3, disturbance_noise: 0.05}", {}),
      drives_plant("noisy", true));
  record("drives_geared_kalman", geared_kalman);
  RecordProperty("drives_geared_kalman_estimate_error_um",
                 std::to_string(geared_kalman.result.summary.max_estimate_error_m * 1e6));
  record("drives_geared_clean", geared_clean);
  record("drives_geared_noisy", geared_noisy);
  RecordProperty("drives_geared_clean_estimate_error_um",
                 std::to_string(geared_clean.result.summary.max_estimate_error_m * 1e6));
  RecordProperty("drives_geared_noisy_estimate_error_um",
                 std::to_string(geared_noisy.result.summary.max_estimate_error_m * 1e6));
  RecordProperty("drives_geared_noisy_limit_hits",
                 std::to_string(geared_noisy.result.summary.limit_hit_samples));
  record("drives_clean", clean);
  record("drives_clean_observer_off", clean_off);
  record("drives_encoders", noisy);
  RecordProperty("drives_clean_estimate_error_um",
                 std::to_string(clean.result.summary.max_estimate_error_m * 1e6));
  RecordProperty("drives_encoders_estimate_error_um",
                 std::to_string(noisy.result.summary.max_estimate_error_m * 1e6));
  // Measured: 13.3 um (13.7 um with the acceleration trend, 29.6 um observer off) against a
  // 9.3 um estimate error; the ideal plant's 0.61 um: the 1.5x is not met without the
  // drive model, the gears' twist is invisible to the motor-side encoders.
  EXPECT_LE(clean.result.summary.max_tracking_error_m,
            0.6 * clean_off.result.summary.max_tracking_error_m);
  EXPECT_LE(clean.result.summary.max_tracking_error_m,
            2.0 * clean.result.summary.max_estimate_error_m);
  // Measured: 21.3 um against a 10.8 um estimate error (21.0 um against 10.9 um with the
  // acceleration trend), no allocation at the limit. Not met:
  // the encoder noise makes the lambda = 1e-12 law dither at rest (947 sign changes), with the
  // Kalman form too (its disturbance_noise 0.05: 27.6 um against 9.9 um, 912).
  EXPECT_LE(noisy.result.summary.max_tracking_error_m,
            2.0 * noisy.result.summary.max_estimate_error_m);
  EXPECT_EQ(noisy.result.summary.limit_hit_samples, 0);
  EXPECT_TRUE(noisy.result.summary.passed) << noisy.result.summary.verdict;
  // The controller declaring its drives (drive_model: the gears' 3e5 N m/rad and the friction
  // of config/plants/with_drives.yaml) reads the joint side, q1_encoder - (tau - tau_f) / k and
  // the twist's rate, and predicts the friction at the plan's drive velocity, its mean and its
  // first moment over the sample (path_controller.hpp). Measured: estimate error 0.072 um
  // (9.25 um without; the gears alone 0.76 um), tracking 0.645 um with the force trend, its fit
  // held where the friction is steep (0.857 um with the acceleration trend; 13.7 um without the
  // drive model; the gears alone 8.38 um) against the ideal plant's 0.611 um: the 1.5x
  // is met (1.06x). With the encoders: estimate 2.84 um (10.8 um), tracking 18.9 um (21.3 um;
  // 22.0 um with the acceleration trend), no limit hit.
  EXPECT_LE(geared_clean.result.summary.max_tracking_error_m,
            1.5 * ideal.result.summary.max_tracking_error_m);
  EXPECT_LE(geared_clean.result.summary.max_estimate_error_m,
            0.02 * clean.result.summary.max_estimate_error_m);
  EXPECT_TRUE(geared_clean.result.summary.passed) << geared_clean.result.summary.verdict;
  EXPECT_LE(geared_noisy.result.summary.max_estimate_error_m,
            0.4 * noisy.result.summary.max_estimate_error_m);
  EXPECT_EQ(geared_noisy.result.summary.limit_hit_samples, 0);
  // Measured: 12.0 um against a 2.60 um estimate error (4.6x), no limit hit, 892 sign changes at
  // rest: the filtered velocity halves the noise's share of the error in motion; the 2x
  // and the rest are not met (README, offset-free action).
  EXPECT_LE(geared_kalman.result.summary.max_tracking_error_m,
            0.7 * geared_noisy.result.summary.max_tracking_error_m);
  EXPECT_EQ(geared_kalman.result.summary.limit_hit_samples, 0);
  EXPECT_TRUE(geared_kalman.result.summary.passed) << geared_kalman.result.summary.verdict;
}

/// The default controller with antibacklash (tau_min 0.5 N m, alternating signs) and the
/// observer entry `observer` (the text after `observer: `).
std::string default_with_antibacklash(const std::string& name, const std::string& observer) {
  return default_controller_with(
      "default_ab_" + name, observer,
      {{"antibacklash: false", "antibacklash: true\n  signs: [1, -1, 1, -1]\n  tau_min: 0.5"}});
}

/// The largest |FM_i| of a run [N, N m].
double max_generalized_force(const RunLog& log) {
  double out = 0.0;
  for (const LogRow& row : log.rows()) out = std::max(out, row.FM.cwiseAbs().maxCoeff());
  return out;
}

TEST(OffsetFree, WithBacklashAndAntibacklashTheObserverDoesNotWindUpAtTheTorqueLimits) {
  // config/plants/with_drives.yaml as it is (backlash 0.3 mrad, its encoders). The observer
  // used to remember the FM it asked for where the allocator produced alpha FM (limits): it read
  // the shortfall as a disturbance and wound up to FM of 9e3 N, a following-error fault.
  const DwellRun run = dwell_run("drives_backlash_windup",
                                 default_with_antibacklash("windup", "{enabled: true, gain: 1.0}"),
                                 source_path("config/plants/with_drives.yaml"));
  record("drives_backlash_observer_on", run);
  RecordProperty("drives_backlash_max_fm", std::to_string(max_generalized_force(run.result.log)));
  EXPECT_TRUE(run.result.fault.empty()) << run.result.fault;
  EXPECT_FALSE(run.result.summary.faulted) << run.result.summary.verdict;
  // Measured: 442 um, FM at most 100 N (16 N on the ideal plant), but the velocity noise
  // still makes the drives cross the play: the limits are hit (see the velocity filter).
  EXPECT_LE(max_generalized_force(run.result.log), 200.0);
}

TEST(OffsetFree, WithBacklashAndAntibacklashTheKalmanFormKeepsTheErrorNearTheEstimateError) {
  // The controller declares its encoders' velocity noise (1e-3 rad/s at the joint, the
  // datasheet) and a slow disturbance (0.05 rad/s^2 per sample): the Kalman gain
  // (K_v = 0.64, K_a Ts = 0.30) no longer lets the velocity noise carry the drives across the play.
  const std::string plant = source_path("config/plants/with_drives.yaml");
  const DwellRun filtered =
      dwell_run("drives_backlash_kalman",
                default_with_antibacklash(
                    "kalman", "{enabled: true, velocity_noise: 1.0e-3, disturbance_noise: 0.05}"),
                plant);
  const DwellRun blind =
      dwell_run("drives_backlash_off", default_with_antibacklash("off", "{enabled: false}"), plant);
  record("drives_backlash_kalman", filtered);
  record("drives_backlash_observer_off", blind);
  RecordProperty("drives_backlash_kalman_estimate_error_um",
                 std::to_string(filtered.result.summary.max_estimate_error_m * 1e6));
  RecordProperty("drives_backlash_observer_off_limit_hits",
                 std::to_string(blind.result.summary.limit_hit_samples));
  // Measured: 63.0 um against a 60.8 um estimate error (the motor-side encoders read the teeth
  // at one side of the 0.3 mrad play, which no estimate can see); observer off 1275 um with
  // 136 allocations at the limits; velocity_gain 0.5 gave 64.6 um against 61.0 um.
  ASSERT_TRUE(filtered.result.summary.passed) << filtered.result.summary.verdict;
  EXPECT_LE(filtered.result.summary.max_tracking_error_m,
            1.2 * filtered.result.summary.max_estimate_error_m);
  EXPECT_EQ(filtered.result.summary.limit_hit_samples, 0);
  EXPECT_EQ(filtered.result.summary.torque_sign_changes, 0);
  EXPECT_EQ(filtered.rest.sign_changes, 0);
  EXPECT_LE(filtered.result.summary.max_tracking_error_m,
            0.2 * blind.result.summary.max_tracking_error_m);
}

}  // namespace
}  // namespace pgpc
