// The single-process closed loop (planner, GPC, allocator, DAE plant) on the shipped configs.

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "offline_loop.hpp"
#include "robot/robot_config.hpp"
#include "test_robots.hpp"
#include "trajectory/trajectory_config.hpp"

namespace pgpc {
namespace {

using test::source_path;

/// A deployment file in the test's temp folder with absolute paths, overriding what is given.
std::string write_deploy(const std::string& name, std::map<std::string, std::string> o) {
  const std::map<std::string, std::string> defaults = {{"robot", "planar_4rrr"},
                                                       {"trajectory", "default"},
                                                       {"controller", "fig3a"},
                                                       {"plant", "ideal"},
                                                       {"timing", "lockstep"}};
  for (const auto& [k, v] : defaults) o.emplace(k, v);
  const std::string file = ::testing::TempDir() + name + ".yaml";
  std::ofstream out(file);
  out << "name: " << name << "\nTs: 0.01\ntiming: " << o["timing"] << "\n"
      << "robot: " << source_path("config/robots/" + o["robot"] + ".yaml") << "\n"
      << "dds: {domain_id: 0, qos_profiles: " << source_path("deploy/qos/profiles.xml") << "}\n"
      << "processes:\n"
      << "  trajectory_planner: {config: "
      << source_path("config/trajectories/" + o["trajectory"] + ".yaml") << "}\n"
      << "  gpc_controller: {config: "
      << source_path("config/controllers/" + o["controller"] + ".yaml") << "}\n"
      << "  drive_allocator: {config: "
      << source_path("config/controllers/" + o["controller"] + ".yaml") << "}\n"
      << "  plant: {component: plant_simulator, config: "
      << source_path("config/plants/" + o["plant"] + ".yaml") << "}\n";
  return file;
}

LoopResult run(const std::string& deploy_file) {
  const RunSetup setup = load_run_setup(deploy_file);
  OfflineLoop loop(setup);
  return loop.run();
}

TEST(ClosedLoop, Fig3aTracksTheDefaultTrajectoryWithinTenMicrometres) {
  const LoopResult r = run(write_deploy("fig3a", {}));
  EXPECT_GT(r.summary.samples, 300);
  EXPECT_LE(r.summary.max_tracking_error_m, 10e-6);  // the paper reports 1 um
  EXPECT_EQ(r.summary.controller_faults, 0);
  EXPECT_EQ(r.summary.allocation_not_ok, 0);
  EXPECT_LT(r.summary.max_estimate_error_m, 1e-9);  // ideal plant: FK recovers the pose
  RecordProperty("max_tracking_error_um", std::to_string(r.summary.max_tracking_error_m * 1e6));
}

TEST(ClosedLoop, SmoothingGivesALargerErrorAndASmallerTorqueIncrement) {
  const LoopResult a = run(write_deploy("fig3a_ref", {}));
  const LoopResult b = run(write_deploy("fig4", {{"controller", "fig4"}}));
  EXPECT_GT(b.summary.max_tracking_error_m, a.summary.max_tracking_error_m);
  EXPECT_LT(b.summary.max_abs_torque_increment_Nm, a.summary.max_abs_torque_increment_Nm);
  RecordProperty("fig4_max_error_um", std::to_string(b.summary.max_tracking_error_m * 1e6));
}

TEST(ClosedLoop, AntibacklashKeepsEveryDriveSignAlongTheWholeTrajectory) {
  const LoopResult r = run(write_deploy("fig3b", {{"controller", "fig3b"}}));
  const RunSetup setup = load_run_setup(write_deploy("fig3b_cfg", {{"controller", "fig3b"}}));
  const auto& s = setup.allocator.allocation;
  EXPECT_EQ(r.summary.torque_sign_changes, 0);
  EXPECT_EQ(r.summary.allocation_not_ok, 0);
  for (const LogRow& row : r.log.rows()) {
    for (Eigen::Index i = 0; i < row.torque.size(); ++i) {
      ASSERT_GE(s.signs(i) * row.torque(i), s.tau_min - 1e-12) << "k " << row.k << " drive " << i;
    }
  }
  EXPECT_LE(r.summary.max_tracking_error_m, 10e-6);
}

TEST(ClosedLoop, AllocatedTorquesReproduceTheGeneralizedForce) {
  const RunSetup setup = load_run_setup(write_deploy("fm_check", {{"controller", "fig3b"}}));
  OfflineLoop loop(setup);
  const LoopResult r = loop.run();
  const RobotModel& model = *setup.model;
  Eigen::VectorXd s(model.coordinate_count());
  Eigen::MatrixXd R(model.coordinate_count(), model.dof());
  for (const LogRow& row : r.log.rows()) {
    ASSERT_TRUE(model.physical_coordinates(row.estimate, s));
    ASSERT_TRUE(model.null_space_basis(s, R));
    const Eigen::MatrixXd RtT = R.middleRows(model.dof(), model.arm_count()).transpose();
    ASSERT_LT((RtT * row.torque - row.FM).norm(), 1e-10) << "k " << row.k;
  }
}

TEST(ClosedLoop, TheDirectDesignTracksToo) {
  const LoopResult r = run(write_deploy("direct", {{"controller", "direct"}}));
  EXPECT_LE(r.summary.max_tracking_error_m, 10e-6);
  EXPECT_EQ(r.summary.controller_faults, 0);
}

TEST(ClosedLoop, TheNonRedundantAndThePointRobotsTrackToo) {
  const LoopResult a =
      run(write_deploy("r3rrr", {{"robot", "planar_3rrr"}, {"trajectory", "small_default"}}));
  EXPECT_LE(a.summary.max_tracking_error_m, 10e-6);
  EXPECT_EQ(a.summary.controller_faults, 0);
  const LoopResult b =
      run(write_deploy("rpoint", {{"robot", "planar_point_3rr"}, {"trajectory", "default_point"}}));
  EXPECT_LE(b.summary.max_tracking_error_m, 10e-6);
  EXPECT_EQ(b.summary.controller_faults, 0);
  RecordProperty("planar_3rrr_max_error_um", std::to_string(a.summary.max_tracking_error_m * 1e6));
  RecordProperty("planar_point_3rr_max_error_um",
                 std::to_string(b.summary.max_tracking_error_m * 1e6));
}

TEST(ClosedLoop, WithDrivesTheErrorIsLargerThanOnTheIdealPlant) {
  const LoopResult ideal =
      run(write_deploy("fig5_ideal", {{"controller", "fig5"}, {"trajectory", "slow"}}));
  const LoopResult drives = run(write_deploy(
      "fig5_drives", {{"controller", "fig5"}, {"trajectory", "slow"}, {"plant", "with_drives"}}));
  EXPECT_GT(drives.summary.max_tracking_error_m, ideal.summary.max_tracking_error_m);
  EXPECT_EQ(drives.summary.torque_sign_changes, 0);      // antibacklash holds on the real gears too
  EXPECT_LT(drives.summary.max_tracking_error_m, 1e-3);  // stable: no limit cycle in the play
}

TEST(ClosedLoop, LockstepRunsRepeatBitForBit) {
  const std::string file =
      write_deploy("repeat", {{"plant", "with_drives"}, {"controller", "fig5"}});
  const LoopResult a = run(file), b = run(file);
  ASSERT_EQ(a.log.rows().size(), b.log.rows().size());
  for (std::size_t i = 0; i < a.log.rows().size(); ++i) {
    ASSERT_EQ(a.log.rows()[i].true_pose, b.log.rows()[i].true_pose) << "row " << i;
    ASSERT_EQ(a.log.rows()[i].torque, b.log.rows()[i].torque) << "row " << i;
  }
}

// The paper's magnitudes on the laboratory-scale default robot (the paper: 1 um for Fig. 3a,
// 2.02 mm for Fig. 4); the bands of the issue that asked for that robot.
TEST(PaperMagnitudes, Fig3aOfTheLaboratoryRobotIsAboutAMicrometre) {
  const LoopResult r = run(source_path("deploy/paper/fig3a.yaml"));
  RecordProperty("fig3a_max_error_um", std::to_string(r.summary.max_tracking_error_m * 1e6));
  EXPECT_EQ(r.info.robot, "planar_4rrr");
  EXPECT_GE(r.summary.max_tracking_error_m, 0.3e-6);
  EXPECT_LE(r.summary.max_tracking_error_m, 3e-6);
  EXPECT_TRUE(r.summary.passed) << r.summary.verdict;
}

TEST(PaperMagnitudes, Fig4OfTheLaboratoryRobotIsAboutTwoMillimetres) {
  const LoopResult r = run(source_path("deploy/paper/fig4.yaml"));
  RecordProperty("fig4_max_error_mm", std::to_string(r.summary.max_tracking_error_m * 1e3));
  EXPECT_GE(r.summary.max_tracking_error_m, 0.67e-3);
  EXPECT_LE(r.summary.max_tracking_error_m, 6e-3);
  EXPECT_TRUE(r.summary.passed) << r.summary.verdict;
}

TEST(Supervision, APathBeyondTheTorqueLimitsFaultsOnItsFollowingError) {
  const std::string traj = ::testing::TempDir() + "fast_path.yaml";
  std::ofstream(traj) << "name: fast\nstart: [0.0, 0.0, 0.0]\nsegments:\n"
                         "  - {type: line, to: [0.25, 0.0, 0.0], duration: 0.267}\n"
                         "  - {type: line, to: [0.0, 0.0, 0.0], duration: 0.267}\n"
                         "  - {type: dwell, duration: 0.2}\n";
  RunSetup setup = load_run_setup(write_deploy("fast", {}));
  setup.trajectory = std::make_unique<Trajectory>(
      Trajectory::plan(load_trajectory_config(traj, 3), *setup.model, setup.deploy.Ts));
  const LoopResult r = OfflineLoop(setup).run();
  EXPECT_TRUE(r.summary.faulted);
  EXPECT_FALSE(r.summary.passed);
  EXPECT_EQ(r.summary.first_fault, "following_error");
  EXPECT_NE(r.fault.find("following error at sample "), std::string::npos);
  EXPECT_GT(r.summary.limit_hit_samples, 0);
  // From the fault on: the safe state, zero torque commanded.
  for (const LogRow& row : r.log.rows()) {
    if (row.k < r.summary.first_fault_sample) continue;
    EXPECT_EQ(row.controller_status, "following_error") << "k " << row.k;
    EXPECT_EQ(row.torque.norm(), 0.0) << "k " << row.k;
  }
  // Without supervision (off in the deploy file) the same run is not a fault, but its
  // allocations at the limits still fail it.
  setup.deploy.supervision.following_error = false;
  const LoopResult unsupervised = OfflineLoop(setup).run();
  EXPECT_FALSE(unsupervised.summary.faulted);
  EXPECT_FALSE(unsupervised.summary.passed) << unsupervised.summary.verdict;
  EXPECT_NE(unsupervised.summary.verdict.find("torque limits hit in"), std::string::npos);
}

TEST(Supervision, AFrozenEncoderFaultsTheRunNamingTheDrive) {
  // The laboratory robot with drives on the slow path; drive 1's encoder sticks at 2 s.
  RunSetup setup = load_run_setup(source_path("deploy/paper/fig5.yaml"));
  setup.plant.encoder.freeze_drive = 1;
  setup.plant.encoder.freeze_at = 2.0;
  const LoopResult r = OfflineLoop(setup).run();
  EXPECT_TRUE(r.summary.faulted);
  EXPECT_EQ(r.summary.first_fault, "encoder_frozen");
  EXPECT_NE(r.fault.find("frozen encoder: drive 1 (0-based)"), std::string::npos) << r.fault;
  RecordProperty("fault", r.fault);
  // Within a tenth of a second of the freeze, and not before it.
  EXPECT_GE(r.summary.first_fault_sample, 200);
  EXPECT_LE(r.summary.first_fault_sample, 210);
  // The same run without the freeze does not fault (noise and quantisation move the readings).
  setup.plant.encoder.freeze_drive = -1;
  EXPECT_FALSE(OfflineLoop(setup).run().summary.faulted);
}

TEST(Supervision, ThePlainPaperLawOnTheDrivesPlantFailsOnItsLimitHits) {
  // deploy/paper/fig5.yaml without antibacklash and smoothing: the law limit-cycles in the gear
  // play with bang-bang torques; the error stays inside the window, the limit share does not.
  const std::string controller = ::testing::TempDir() + "fig5_plain.yaml";
  std::ofstream(controller) << "name: fig5_plain\n"
                               "gpc: {criterion: paper, lambda: 1.0e-10}\n"
                               "allocation: {antibacklash: false}\n";
  RunSetup setup = load_run_setup(source_path("deploy/paper/fig5.yaml"));
  setup.controller = setup.allocator = load_controller_config(controller, *setup.model);
  const LoopResult r = OfflineLoop(setup).run();
  RecordProperty("limit_hit_samples", std::to_string(r.summary.limit_hit_samples));
  EXPECT_FALSE(r.summary.faulted);
  EXPECT_FALSE(r.summary.passed);
  EXPECT_GT(r.summary.limit_hit_samples, r.summary.samples / 20);
}

/// The largest torque change from one sample to the next over a run [N m].
double largest_torque_step(const RunLog& log) {
  double step = 0.0;
  for (std::size_t r = 1; r < log.rows().size(); ++r) {
    step = std::max(step, (log.rows()[r].torque - log.rows()[r - 1].torque).cwiseAbs().maxCoeff());
  }
  return step;
}

/// The 5-drive test robot (two redundant drives) on a figure-eight near its workspace edge.
RunSetup five_drive_setup(const std::string& controller) {
  RunSetup setup = load_run_setup(write_deploy("five_" + controller, {}));
  setup.model = std::make_unique<RobotModel>(
      load_robot_description(source_path("tests/config/planar_5rrr.yaml")));
  setup.plant_model = std::make_unique<RobotModel>(setup.model->description());
  setup.trajectory = std::make_unique<Trajectory>(Trajectory::plan(
      load_trajectory_config(source_path("tests/config/figure_eight_edge.yaml"), 3), *setup.model,
      setup.deploy.Ts));
  setup.controller = setup.allocator =
      load_controller_config(source_path("tests/config/" + controller + ".yaml"), *setup.model);
  return setup;
}

/// The drives that lost their margin are named (AllocationResult's lost_sign, logged), and
/// only where the allocation says so: the bit of drive i is set exactly where its torque is
/// below tau_min on its sign's side.
void expect_lost_signs_named(const RunSetup& setup, const LoopResult& run) {
  const double tau_min = setup.allocator.allocation.tau_min;
  const Eigen::VectorXd& signs = setup.allocator.allocation.signs;
  for (const LogRow& row : run.log.rows()) {
    if (row.allocation_status == "sign_infeasible") {
      EXPECT_NE(row.lost_sign, 0u) << "k " << row.k;
    } else {
      EXPECT_EQ(row.lost_sign, 0u) << "k " << row.k;
    }
    for (Eigen::Index i = 0; i < row.torque.size(); ++i) {
      const bool below = signs(i) * row.torque(i) < tau_min - 1e-9;
      EXPECT_EQ(below, (row.lost_sign >> i & 1u) != 0) << "k " << row.k << " drive " << i;
    }
  }
}

TEST(Antibacklash, WhereTheSignsCannotAllHoldThePreloadIsGivenUpAsARamp) {
  const RunSetup with = five_drive_setup("antibacklash_5");
  const LoopResult ab = OfflineLoop(with).run();
  const RunSetup without = five_drive_setup("no_antibacklash_5");
  const LoopResult plain = OfflineLoop(without).run();
  ASSERT_GT(ab.summary.sign_infeasible_samples, 0) << "the case no longer reaches the edge";
  const double step_ab = largest_torque_step(ab.log), step_plain = largest_torque_step(plain.log);
  RecordProperty("largest_step_antibacklash_Nm", std::to_string(step_ab));
  RecordProperty("largest_step_without_Nm", std::to_string(step_plain));
  RecordProperty("sign_infeasible_samples", std::to_string(ab.summary.sign_infeasible_samples));
  EXPECT_LE(step_ab, 2.0 * step_plain);
  EXPECT_EQ(ab.summary.limit_hit_samples, 0);
  EXPECT_TRUE(ab.summary.passed) << ab.summary.verdict;
  expect_lost_signs_named(with, ab);
}

TEST(Antibacklash, UnderTheTrackingCriterionTheRateBoundKeepsTheStepWithinTwiceThePlainOne) {
  const RunSetup with = five_drive_setup("antibacklash_5_tracking");
  const LoopResult ab = OfflineLoop(with).run();
  const RunSetup without = five_drive_setup("no_antibacklash_5_tracking");
  const LoopResult plain = OfflineLoop(without).run();
  ASSERT_GT(ab.summary.sign_infeasible_samples, 0) << "the case no longer reaches the edge";
  const double step_ab = largest_torque_step(ab.log), step_plain = largest_torque_step(plain.log);
  RecordProperty("largest_step_antibacklash_Nm", std::to_string(step_ab));
  RecordProperty("largest_step_without_Nm", std::to_string(step_plain));
  RecordProperty("max_error_um", std::to_string(ab.summary.max_tracking_error_m * 1e6));
  // Measured: 1.427 N m against 0.746 N m (1.91x); rate_before_margins false: 1.4925 (2.001x).
  EXPECT_LE(step_ab, 2.0 * step_plain);
  EXPECT_EQ(ab.summary.limit_hit_samples, 0);
  EXPECT_TRUE(ab.summary.passed) << ab.summary.verdict;
  EXPECT_LE(ab.summary.max_tracking_error_m, 2.0 * plain.summary.max_tracking_error_m);
  expect_lost_signs_named(with, ab);  // rate_before_margins: the same naming
}

TEST(Antibacklash, APreferredPreviousPreloadRelaxesInsteadOfWindingUp) {
  RunSetup previous = five_drive_setup("antibacklash_5");
  previous.allocator.allocation.prefer_previous = true;
  const LoopResult relaxed = OfflineLoop(previous).run();
  const LoopResult minimum = OfflineLoop(five_drive_setup("antibacklash_5")).run();
  // At rest after the figure-eight: the preload the edge needed is gone, as with the
  // minimum-norm preference (0.5 s at a 0.1 s time constant).
  const Eigen::VectorXd& a = relaxed.log.rows().back().torque;
  const Eigen::VectorXd& b = minimum.log.rows().back().torque;
  RecordProperty("rest_preload_difference_Nm", std::to_string((a - b).cwiseAbs().maxCoeff()));
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 0.02 * previous.allocator.allocation.tau_min);
}

TEST(RunSetup, AModelErrorChangesThePlantsRobotAndNotTheControllers) {
  const std::string file = write_deploy("model_error", {});
  {
    std::ifstream in(file);
    std::stringstream text;
    text << in.rdbuf();
    std::string deploy = text.str();
    const std::string plant_line = "  plant: {component: plant_simulator, config: ";
    const std::size_t at = deploy.find(plant_line);
    ASSERT_NE(at, std::string::npos);
    const std::size_t end = deploy.find("}\n", at);
    deploy.insert(end,
                  ", model_error: {link_mass_scale: 1.2, payload: {mass: 0.5, inertia: 2.6e-3}}");
    std::ofstream(file) << deploy;
  }
  const RunSetup setup = load_run_setup(file);
  const RobotDescription& model = setup.model->description();
  const RobotDescription& plant = setup.plant_model->description();
  EXPECT_EQ(model.name, "planar_4rrr");
  for (std::size_t i = 0; i < model.arms.size(); ++i) {
    EXPECT_DOUBLE_EQ(plant.arms[i].m1, 1.2 * model.arms[i].m1);
    EXPECT_DOUBLE_EQ(plant.arms[i].I2, 1.2 * model.arms[i].I2);
  }
  EXPECT_DOUBLE_EQ(plant.platform.mass, model.platform.mass + 0.5);
  EXPECT_DOUBLE_EQ(plant.platform.inertia, model.platform.inertia + 2.6e-3);
  EXPECT_NE(run_info(setup).plant.find("(model error)"), std::string::npos);
}

TEST(RunSetup, ABadDeployFileNamesTheKey) {
  const std::string file = ::testing::TempDir() + "bad_deploy.yaml";
  {
    std::ofstream out(file);
    out << "name: bad\nTs: 0.01\ntiming: sometimes\n";
  }
  try {
    load_run_setup(file);
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("timing: must be one of"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pgpc
