// Plant simulator: the DAE (1) integrated in physical coordinates, its drive and gear effects,
// its measurements and its safety checks.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "config/config_node.hpp"
#include "malloc_counter.hpp"
#include "sim/plant_simulator.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

using test::load_shipped_robot;
using test::source_path;
using test::test_pose;

constexpr double kTs = 0.01;  // the paper's sampling period [s]

PlantConfig shipped_plant(const std::string& name) {
  return load_plant_config(source_path("config/plants/" + name + ".yaml"));
}

/// A pose off the symmetric home, so that no term vanishes by symmetry.
Eigen::VectorXd start_pose(const RobotModel& model) { return test_pose(model, 0.01, -0.005, 0.0); }
Eigen::VectorXd start_rate(const RobotModel& model) { return test_pose(model, 0.01, -0.006, 0.05); }

/// The with_drives profile with exact encoders, so the tests see the mechanics alone.
PlantConfig drives_with_exact_encoders(const std::string& profile = "with_drives_small") {
  PlantConfig c = shipped_plant(profile);
  c.encoder.counts_per_revolution = 0;
  c.encoder.angle_noise = 0.0;
  c.encoder.velocity_noise = 0.0;
  return c;
}

struct EnergyRun {
  double max_energy_error = 0.0;         // max |E(t) - E(0)| [J]
  double max_kinetic = 0.0;              // peak kinetic energy of the links [J]
  double max_constraint = 0.0;           // max |f(s)| [m]
  double max_velocity_constraint = 0.0;  // max |Phi_s s'| [m/s]
  int not_ok = 0;                        // steps that did not return kOk
};

/// Ten seconds of the unforced plant from (x0, x0') with energy and drift bookkeeping.
EnergyRun run_unforced(PlantSimulator& plant, double duration) {
  const RobotModel& model = plant.model();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.arm_count());
  EnergyRun out;
  const double E0 = plant.energy();
  const int steps = static_cast<int>(std::lround(duration / plant.sample_time()));
  for (int k = 0; k < steps; ++k) {
    if (plant.step(zero) != PlantStatus::kOk) ++out.not_ok;
    out.max_energy_error = std::max(out.max_energy_error, std::abs(plant.energy() - E0));
    out.max_kinetic = std::max(out.max_kinetic,
                               model.kinetic_energy(plant.coordinates(), plant.coordinate_rates()));
    out.max_constraint = std::max(out.max_constraint, plant.constraint_error());
    out.max_velocity_constraint =
        std::max(out.max_velocity_constraint, plant.velocity_constraint_error());
  }
  return out;
}

class PlantOnShippedRobot : public ::testing::TestWithParam<std::string> {
 protected:
  RobotModel model_ = load_shipped_robot(GetParam());
};

// Zero gravity (the shipped robots are horizontal): the energy is the kinetic energy alone.
// Measured: 1e-14 relative, |f| < 1e-14 m over 10 s at 10 sub-steps.
TEST_P(PlantOnShippedRobot, UnforcedIdealPlantConservesEnergy) {
  PlantSimulator plant;
  plant.configure(model_, shipped_plant("ideal"), kTs, start_pose(model_));
  plant.set_state(start_pose(model_), start_rate(model_));
  const double E0 = plant.energy();
  ASSERT_GT(E0, 0.0);
  const EnergyRun run = run_unforced(plant, 10.0);
  EXPECT_EQ(run.not_ok, 0);
  EXPECT_LT(run.max_energy_error / E0, 1e-9);
  EXPECT_LT(run.max_constraint, 1e-11);
  EXPECT_LT(run.max_velocity_constraint, 1e-12);
}

// A vertical robot falls freely: the energy swings between T and V (the zero of V is arbitrary,
// so the error is measured against the energy exchanged, the peak kinetic energy). The fall is
// violent and passes through leg singularities (|sin(q2 - q1)| -> 0), where (1) in s stays
// solvable because Phi_s keeps full rank; 40 sub-steps resolve it. Measured: 1.7e-8 (4rrr),
// 6.5e-8 (3rrr), 2.4e-9 (point 3rr) of the peak kinetic energy; 2e-12 m drift.
TEST_P(PlantOnShippedRobot, UnforcedIdealPlantUnderGravityConservesEnergy) {
  RobotDescription vertical = model_.description();
  vertical.gravity = Eigen::Vector2d(0.0, -9.81);
  const RobotModel model(vertical);
  PlantConfig config = shipped_plant("ideal");
  config.substeps = 40;
  PlantSimulator plant;
  plant.configure(model, config, kTs, start_pose(model));
  plant.set_state(start_pose(model), start_rate(model));
  const EnergyRun run = run_unforced(plant, 10.0);
  EXPECT_EQ(run.not_ok, 0);
  ASSERT_GT(run.max_kinetic, 0.1);  // it really fell
  EXPECT_LT(run.max_energy_error / run.max_kinetic, 1e-6);
  EXPECT_LT(run.max_constraint, 1e-10);
}

// Independent route: s'' from the plant's KKT solve of (1) against R x'' + R' x' with x'' from
// the reduced ODE (2) of the model, at seeded states and torques.
TEST_P(PlantOnShippedRobot, PlantAccelerationAgreesWithReducedOde) {
  PlantSimulator plant;
  plant.configure(model_, shipped_plant("ideal"), kTs, start_pose(model_));
  ReducedTerms terms;
  model_.resize(terms);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> p(-0.03, 0.03), r(-0.2, 0.2), v(-0.3, 0.3), u(-1.0, 1.0);
  const int n = model_.dof(), m = model_.arm_count(), ns = model_.coordinate_count();
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd x = test_pose(model_, p(rng), p(rng), r(rng));
    const Eigen::VectorXd dx = test_pose(model_, v(rng), v(rng), 3.0 * v(rng));
    Eigen::VectorXd tau(m);
    for (int i = 0; i < m; ++i) tau(i) = u(rng);
    plant.set_state(x, dx);
    Eigen::VectorXd dds(ns);
    ASSERT_TRUE(plant.coordinate_accelerations(tau, dds));

    ASSERT_TRUE(model_.reduced_terms(x, dx, terms));
    const Eigen::VectorXd FM = terms.RtT * tau;
    Eigen::VectorXd ddx(n);
    model_.reduced_acceleration(terms, FM, ddx);
    const Eigen::VectorXd expected = terms.R * ddx + terms.dR * dx;
    EXPECT_LT((dds - expected).norm(), 1e-9 * (1.0 + expected.norm())) << "trial " << trial;
  }
}

// The whole sample: step() (RK4 on (1), torque held) against RK4 on the reduced ODE (2).
TEST_P(PlantOnShippedRobot, OneSampleAgreesWithIntegratedReducedOde) {
  PlantSimulator plant;
  plant.configure(model_, shipped_plant("ideal"), kTs, start_pose(model_));
  const Eigen::VectorXd x0 = start_pose(model_), dx0 = start_rate(model_);
  plant.set_state(x0, dx0);
  const int n = model_.dof(), m = model_.arm_count();
  Eigen::VectorXd tau(m);
  for (int i = 0; i < m; ++i) tau(i) = 0.2 * std::cos(1.0 + i);
  ASSERT_EQ(plant.step(tau), PlantStatus::kOk);

  ReducedTerms terms;
  model_.resize(terms);
  // X = [x, x'], X' = [x', x''(x, x')]
  auto rate = [&](const Eigen::VectorXd& X) {
    EXPECT_TRUE(model_.reduced_terms(X.head(n), X.tail(n), terms));
    Eigen::VectorXd ddx(n), dX(2 * n);
    model_.reduced_acceleration(terms, terms.RtT * tau, ddx);
    dX << X.tail(n), ddx;
    return dX;
  };
  Eigen::VectorXd X(2 * n);
  X << x0, dx0;
  const int substeps = 100;
  const double h = kTs / substeps;
  for (int k = 0; k < substeps; ++k) {
    const Eigen::VectorXd k1 = rate(X), k2 = rate(X + 0.5 * h * k1), k3 = rate(X + 0.5 * h * k2),
                          k4 = rate(X + h * k3);
    X += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  EXPECT_LT((plant.true_pose() - X.head(n)).norm(), 1e-11);
  EXPECT_LT((plant.true_velocity() - X.tail(n)).norm(), 1e-9);
}

/// The plant profiles whose solves differ: ideal (projection), ideal with Baumgarte instead,
/// rigid gear (rotor inertia in M(q1, q1), friction on q1'), two-mass gear with and without
/// backlash; the drives of the profile made for the robot (the laboratory robot's, or the small
/// robots').
std::vector<std::pair<std::string, PlantConfig>> solve_variants(const std::string& robot) {
  PlantConfig baumgarte = shipped_plant("ideal");
  baumgarte.constraint.baumgarte_rate = 20.0;
  baumgarte.constraint.projection = false;
  const PlantConfig drives =
      drives_with_exact_encoders(robot == "planar_4rrr" ? "with_drives" : "with_drives_small");
  PlantConfig rigid = drives;
  rigid.drives.gear_stiffness = rigid.drives.gear_damping = rigid.drives.backlash = 0.0;
  PlantConfig smooth = drives;
  smooth.drives.backlash = 0.0;
  return {{"ideal", shipped_plant("ideal")},
          {"ideal_baumgarte", baumgarte},
          {"rigid_gear", rigid},
          {"two_mass_no_backlash", smooth},
          {"two_mass", drives}};
}

// The block-structured solve of (1) against the dense reference route, at seeded states and
// over a second under a torque sequence. Over a run, "to rounding" means: about as far apart as
// the dense route from itself under a rounding-size nudge (torques scaled by 1 + 1e-15), which
// the stiff, non-smooth gear model amplifies. Measured, block vs dense against nudged: up to
// 1.5e-15 m against 2e-15 m (rigid models), 1e-14 against 1.3e-14 m (two-mass gear), up to
// 1.1e-11 m against 9e-12 m (two-mass with backlash, where the contact switches; the laboratory
// robot, heavier, stays within 1e-16 m).
TEST_P(PlantOnShippedRobot, BlockSolveAgreesWithTheDenseReference) {
  const int m = model_.arm_count(), ns = model_.coordinate_count();
  for (const auto& [name, config] : solve_variants(GetParam())) {
    PlantSimulator blocks, dense, nudged;
    for (PlantSimulator* plant : {&blocks, &dense, &nudged}) {
      plant->configure(model_, config, kTs, start_pose(model_));
    }
    dense.use_dense_reference(true);
    nudged.use_dense_reference(true);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> p(-0.03, 0.03), r(-0.2, 0.2), v(-0.3, 0.3), u(-1.0, 1.0);
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd x = test_pose(model_, p(rng), p(rng), r(rng));
      const Eigen::VectorXd dx = test_pose(model_, v(rng), v(rng), 3.0 * v(rng));
      Eigen::VectorXd tau(m);
      for (int i = 0; i < m; ++i) tau(i) = u(rng);
      blocks.set_state(x, dx);
      dense.set_state(x, dx);
      Eigen::VectorXd a(ns), b(ns);
      ASSERT_TRUE(blocks.coordinate_accelerations(tau, a));
      ASSERT_TRUE(dense.coordinate_accelerations(tau, b));
      EXPECT_LT((a - b).norm(), 1e-13 * b.norm()) << name << ", trial " << trial;
    }
    for (PlantSimulator* plant : {&blocks, &dense, &nudged}) {
      plant->set_state(start_pose(model_), start_rate(model_));
    }
    Eigen::VectorXd tau(m);
    double apart = 0.0, rate_apart = 0.0, nudged_apart = 0.0, nudged_rate_apart = 0.0;
    const auto distance = [](const PlantSimulator& a, const PlantSimulator& b) {
      double d = (a.coordinates() - b.coordinates()).norm();
      if (a.two_mass()) d = std::max(d, (a.motor_angles() - b.motor_angles()).norm());
      return d;
    };
    const auto rate_distance = [](const PlantSimulator& a, const PlantSimulator& b) {
      return (a.coordinate_rates() - b.coordinate_rates()).norm();
    };
    for (int k = 0; k < 100; ++k) {
      for (int i = 0; i < m; ++i) {  // 0.05 N m on the small robots
        tau(i) = 0.025 * model_.description().arms[static_cast<std::size_t>(i)].torque_limit *
                 std::sin(0.1 * k + i);
      }
      ASSERT_EQ(blocks.step(tau), PlantStatus::kOk) << name;
      ASSERT_EQ(dense.step(tau), PlantStatus::kOk) << name;
      ASSERT_EQ(nudged.step((1.0 + 1e-15) * tau), PlantStatus::kOk) << name;
      apart = std::max(apart, distance(blocks, dense));
      rate_apart = std::max(rate_apart, rate_distance(blocks, dense));
      nudged_apart = std::max(nudged_apart, distance(nudged, dense));
      nudged_rate_apart = std::max(nudged_rate_apart, rate_distance(nudged, dense));
    }
    EXPECT_LT(apart, 100.0 * nudged_apart + 1e-14) << name;
    EXPECT_LT(rate_apart, 100.0 * nudged_rate_apart + 1e-13) << name;
    EXPECT_LT(apart, 1e-9) << name;  // [m]: the drift limit, whatever the nudge did
    EXPECT_LT(rate_apart, 1e-6) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, PlantOnShippedRobot,
                         ::testing::ValuesIn(test::shipped_robot_names()));

class PlantProfiles : public ::testing::TestWithParam<std::string> {};

TEST_P(PlantProfiles, StepAndMeasureAllocateNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  // Each profile on the robot it was made for.
  const RobotModel model = load_shipped_robot(
      GetParam() == std::string("with_drives") ? "planar_4rrr" : "planar_4rrr_small");
  const bool baumgarte = GetParam() == std::string("ideal_baumgarte");
  PlantConfig config = shipped_plant(baumgarte ? "ideal" : GetParam());
  if (baumgarte) {  // the other stabilisation path
    config.constraint.baumgarte_rate = 20.0;
    config.constraint.projection = false;
  }
  PlantSimulator plant;
  plant.configure(model, config, kTs, start_pose(model));
  const int m = model.arm_count();
  Eigen::VectorXd tau = Eigen::VectorXd::Constant(m, 0.1), q1(m), dq1(m);
  Eigen::VectorXd too_large = Eigen::VectorXd::Constant(m, 100.0);
  Eigen::VectorXd broken = tau;
  broken(1) = std::numeric_limits<double>::quiet_NaN();
  double sink = 0.0;
  std::size_t allocations = 0;
  {
    test::MallocCounter counter;
    for (int k = 0; k < 5; ++k) {
      plant.step(tau);
      plant.measure(q1, dq1);
      sink += plant.energy() + plant.constraint_error() + plant.true_pose()(0);
    }
    plant.step(too_large);
    plant.step(broken);
    plant.measure(q1, dq1);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

INSTANTIATE_TEST_SUITE_P(Shipped, PlantProfiles,
                         ::testing::Values("ideal", "with_drives", "with_drives_small",
                                           "ideal_baumgarte"));

/// Measurements of 50 samples under a fixed torque sequence.
std::vector<double> measurement_record(const PlantConfig& config) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantSimulator plant;
  plant.configure(model, config, kTs, start_pose(model));
  const int m = model.arm_count();
  Eigen::VectorXd tau(m), q1(m), dq1(m);
  std::vector<double> out;
  for (int k = 0; k < 50; ++k) {
    for (int i = 0; i < m; ++i) tau(i) = 0.05 * std::sin(0.1 * k + i);
    plant.step(tau);
    plant.measure(q1, dq1);
    out.insert(out.end(), q1.data(), q1.data() + m);
    out.insert(out.end(), dq1.data(), dq1.data() + m);
  }
  return out;
}

TEST(PlantMeasurement, SameSeedGivesBitIdenticalMeasurements) {
  const PlantConfig config = shipped_plant("with_drives_small");
  const std::vector<double> a = measurement_record(config), b = measurement_record(config);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "entry " << i;
}

TEST(PlantMeasurement, AnotherSeedGivesOtherMeasurements) {
  PlantConfig config = shipped_plant("with_drives_small");
  const std::vector<double> a = measurement_record(config);
  config.encoder.seed = 2;
  const std::vector<double> b = measurement_record(config);
  int differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differing += a[i] != b[i] ? 1 : 0;
  EXPECT_GT(differing, static_cast<int>(a.size()) / 2);
}

TEST(PlantMeasurement, IdealPlantMeasuresTheExactJointState) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantSimulator plant;
  plant.configure(model, shipped_plant("ideal"), kTs, start_pose(model));
  plant.set_state(start_pose(model), start_rate(model));
  Eigen::VectorXd q1(4), dq1(4);
  plant.measure(q1, dq1);
  EXPECT_EQ(q1, plant.coordinates().segment(3, 4));
  EXPECT_EQ(dq1, plant.coordinate_rates().segment(3, 4));
}

TEST(PlantMeasurement, EncoderQuantisationIsVisibleInTheMeasurement) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  for (const double noise : {0.0, 1e-5}) {
    PlantConfig config = drives_with_exact_encoders();
    config.encoder.counts_per_revolution = 4096;
    config.encoder.angle_noise = noise;
    PlantSimulator plant;
    plant.configure(model, config, kTs, start_pose(model));
    const double count = plant.encoder_resolution()(0);
    EXPECT_NEAR(count, 2.0 * std::acos(-1.0) / (4096 * 20.0), 1e-18);
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(4), q1(4), dq1(4);
    tau(0) = 0.05;
    std::set<long> counts_seen;
    for (int k = 0; k < 30; ++k) {
      plant.step(tau);
      plant.measure(q1, dq1);
      const double in_counts = q1(0) / count;
      EXPECT_NEAR(in_counts, std::round(in_counts), 1e-6) << "a reading off the encoder grid";
      if (noise == 0.0) {
        EXPECT_LE(std::abs(q1(0) - plant.motor_angles()(0)), 0.5 * count + 1e-15);
      }
      counts_seen.insert(std::lround(in_counts));
    }
    EXPECT_GT(counts_seen.size(), 3u) << "the drive moved through several counts";
  }
}

TEST(PlantSafety, NonFiniteTorqueIsNeverIntegrated) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  for (const char* profile : {"ideal", "with_drives_small"}) {
    PlantSimulator broken, reference;
    broken.configure(model, shipped_plant(profile), kTs, start_pose(model));
    reference.configure(model, shipped_plant(profile), kTs, start_pose(model));
    broken.set_state(start_pose(model), start_rate(model));
    reference.set_state(start_pose(model), start_rate(model));
    Eigen::VectorXd tau = Eigen::VectorXd::Constant(4, 0.3);
    tau(2) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(broken.step(tau), PlantStatus::kNonFinite) << profile;
    tau(2) = -std::numeric_limits<double>::infinity();
    EXPECT_EQ(broken.step(tau), PlantStatus::kNonFinite) << profile;
    EXPECT_EQ(broken.step(Eigen::VectorXd::Constant(3, 0.3)), PlantStatus::kNonFinite) << "size";
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(reference.step(Eigen::VectorXd::Zero(4)), PlantStatus::kOk);
    EXPECT_EQ(broken.applied_torque(), DriveVector::Zero(4));
    EXPECT_EQ(broken.coordinates(), reference.coordinates()) << profile;
    EXPECT_EQ(broken.coordinate_rates(), reference.coordinate_rates()) << profile;
    EXPECT_EQ(broken.non_finite_count(), 3);
    EXPECT_EQ(broken.sample(), 3u);
    EXPECT_TRUE(broken.coordinates().allFinite());
  }
}

TEST(PlantSafety, OverLimitTorqueIsClamped) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  const double limit = model.description().arms[0].torque_limit;
  PlantSimulator clamped, reference;
  clamped.configure(model, shipped_plant("with_drives_small"), kTs, start_pose(model));
  reference.configure(model, shipped_plant("with_drives_small"), kTs, start_pose(model));
  Eigen::VectorXd too_large(4), at_limit(4);
  too_large << 10.0 * limit, -1e9, 0.5, -0.25;
  at_limit << limit, -limit, 0.5, -0.25;
  EXPECT_EQ(clamped.step(too_large), PlantStatus::kTorqueLimited);
  EXPECT_EQ(reference.step(at_limit), PlantStatus::kOk);
  EXPECT_EQ(clamped.applied_torque(), at_limit);
  EXPECT_EQ(clamped.coordinates(), reference.coordinates());
  EXPECT_EQ(clamped.torque_limited_count(), 1);
  EXPECT_EQ(reference.torque_limited_count(), 0);
}

TEST(PlantSafety, ConstraintDriftBeyondTheBoundIsReported) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantConfig config = shipped_plant("ideal");
  config.constraint.projection = false;  // RK4 alone drifts by ~1e-15 m per sample here
  config.constraint.drift_limit = 1e-18;
  PlantSimulator plant;
  plant.configure(model, config, kTs, start_pose(model));
  plant.set_state(start_pose(model), start_rate(model));
  PlantStatus status = PlantStatus::kOk;
  for (int k = 0; k < 10 && status == PlantStatus::kOk; ++k)
    status = plant.step(Eigen::VectorXd::Zero(4));
  EXPECT_EQ(status, PlantStatus::kConstraintDrift);
  EXPECT_GE(plant.constraint_drift_count(), 1);
}

// --- with_drives ---

/// Joint displacement |q1(t) - q1(0)| of drive 0 after `duration` under a constant torque on it.
double joint_travel(const PlantConfig& config, double torque, double duration) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantSimulator plant;
  plant.configure(model, config, kTs, start_pose(model));
  const double q1_start = plant.coordinates()(3);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(4);
  tau(0) = torque;
  for (int k = 0; k < static_cast<int>(std::lround(duration / kTs)); ++k) {
    EXPECT_EQ(plant.step(tau), PlantStatus::kOk);
  }
  return std::abs(plant.coordinates()(3) - q1_start);
}

// Below the breakaway torque c the smooth law lets the drive creep at v_eps atanh(tau / c) at
// most (5.5e-3 rad/s at tau = c/2; a true stick would need a tiny v_eps and a stiff rotor
// mode); without friction the same torque accelerates the robot.
TEST(PlantDrives, TorqueBelowCoulombBreakawayBarelyMovesARestingRobot) {
  const PlantConfig with_friction = drives_with_exact_encoders();
  PlantConfig frictionless = with_friction;
  frictionless.drives.coulomb_friction = 0.0;
  frictionless.drives.viscous_friction = 0.0;
  const double torque = 0.5 * with_friction.drives.coulomb_friction;
  const double duration = 1.0;
  const double stuck = joint_travel(with_friction, torque, duration);
  const double free = joint_travel(frictionless, torque, duration);
  EXPECT_LT(stuck, duration * std::atanh(0.5) * with_friction.drives.coulomb_velocity);
  EXPECT_LT(stuck, 0.05 * free) << "stuck " << stuck << " rad, free " << free << " rad";
}

// Pushing drive 0 closes its backlash: the motor leads the joint by half the play plus the gear
// spring's twist; reversing the torque makes it trail by as much.
TEST(PlantDrives, BacklashMakesTheMeasuredMotorAngleDifferFromTheJointAngle) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  const PlantConfig config = drives_with_exact_encoders();
  const double half = 0.5 * config.drives.backlash, k = config.drives.gear_stiffness;
  PlantSimulator plant;
  plant.configure(model, config, kTs, start_pose(model));
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(4), q1(4), dq1(4);
  for (const double torque : {0.1, -0.1}) {
    tau(0) = torque;
    for (int s = 0; s < 20; ++s) plant.step(tau);
    plant.measure(q1, dq1);
    const double lead = q1(0) - plant.coordinates()(3);
    EXPECT_GT(std::abs(lead), half) << "torque " << torque;
    EXPECT_LT(std::abs(lead), half + 2.0 * std::abs(torque) / k) << "torque " << torque;
    EXPECT_GT(lead * torque, 0.0) << "the motor leads in the direction it pushes";
  }
  // The shipped encoders resolve it: the play is several counts wide.
  PlantSimulator shipped;
  shipped.configure(model, shipped_plant("with_drives_small"), kTs, start_pose(model));
  tau(0) = 0.1;
  for (int s = 0; s < 20; ++s) shipped.step(tau);
  shipped.measure(q1, dq1);
  EXPECT_GT(q1(0) - shipped.coordinates()(3), 3.0 * shipped.encoder_resolution()(0));
}

// Friction and gear damping only take energy out: E (links, rotors, gear springs) never rises,
// with the two-mass gear and with a rigid one (rotor inertia in M(q1, q1)).
TEST(PlantDrives, UnforcedPlantWithDrivesOnlyLosesEnergy) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantConfig rigid = drives_with_exact_encoders();
  rigid.drives.gear_stiffness = rigid.drives.gear_damping = rigid.drives.backlash = 0.0;
  for (const PlantConfig& config : {drives_with_exact_encoders(), rigid}) {
    PlantSimulator plant;
    plant.configure(model, config, kTs, start_pose(model));
    EXPECT_EQ(plant.two_mass(), config.drives.gear_stiffness > 0.0);
    plant.set_state(start_pose(model), 10.0 * start_rate(model));
    double previous = plant.energy();
    const double E0 = previous;
    for (int k = 0; k < 100; ++k) {
      ASSERT_EQ(plant.step(Eigen::VectorXd::Zero(4)), PlantStatus::kOk);
      EXPECT_LE(plant.energy(), previous + 1e-12 * E0) << "sample " << k;
      previous = plant.energy();
    }
    EXPECT_LT(previous, 0.9 * E0);
  }
}

// Without losses the two-mass model's energy (links + rotors + gear springs) is conserved.
// Measured: 1.7e-10 relative over 1 s.
TEST(PlantDrives, LosslessTwoMassPlantConservesItsEnergy) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantConfig config = drives_with_exact_encoders();
  config.drives.viscous_friction = config.drives.coulomb_friction = 0.0;
  config.drives.gear_damping = 0.0;
  config.drives.backlash = 0.0;
  PlantSimulator plant;
  plant.configure(model, config, kTs, start_pose(model));
  plant.set_state(start_pose(model), 10.0 * start_rate(model));
  const EnergyRun run = run_unforced(plant, 1.0);
  EXPECT_EQ(run.not_ok, 0);
  EXPECT_LT(run.max_energy_error / plant.energy(), 1e-8);
}

TEST(PlantDrives, TooFewSubstepsForTheStiffGearAreRejected) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantConfig config = shipped_plant("with_drives_small");
  config.substeps = 10;
  PlantSimulator plant;
  try {
    plant.configure(model, config, kTs, start_pose(model));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("with_drives_small.yaml: substeps: 10"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("use substeps >= 19"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(plant.configured());
}

// --- config ---

std::string write_plant_file(const std::string& name, const std::string& text) {
  const std::string file = ::testing::TempDir() + name;
  std::ofstream(file) << text;
  return file;
}

std::string config_error_of(const std::function<void()>& load) {
  try {
    load();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no ConfigError";
}

TEST(PlantConfigFile, ShippedProfilesLoad) {
  const PlantConfig ideal = shipped_plant("ideal");
  EXPECT_EQ(ideal.profile, PlantProfile::kIdeal);
  const PlantConfig drives = shipped_plant("with_drives_small");
  EXPECT_EQ(drives.profile, PlantProfile::kWithDrives);
  EXPECT_TRUE(drives.drives.two_mass());
  EXPECT_EQ(drives.encoder.counts_per_revolution, 4096);
  EXPECT_EQ(drives.encoder.seed, 1u);
  const PlantConfig lab = shipped_plant("with_drives");
  EXPECT_TRUE(lab.drives.two_mass());
  EXPECT_EQ(lab.encoder.counts_per_revolution, 131072);
  // The laboratory profile is stable on the laboratory robot at its sub-steps.
  PlantSimulator plant;
  EXPECT_NO_THROW(
      plant.configure(load_shipped_robot("planar_4rrr"), lab, kTs, Eigen::Vector3d::Zero()));
}

TEST(PlantConfigFile, UnknownKeyIsRejectedNamingIt) {
  const std::string file = write_plant_file(
      "typo_plant.yaml", "profile: with_drives\ndrives: {viscous_frictoin: 1.0e-3}\n");
  const std::string message = config_error_of([&] { load_plant_config(file); });
  EXPECT_NE(message.find("typo_plant.yaml: drives.viscous_frictoin: unknown key"),
            std::string::npos)
      << message;
}

TEST(PlantConfigFile, NegativeFrictionIsRejectedNamingTheKey) {
  const std::string file = write_plant_file(
      "negative_plant.yaml", "profile: with_drives\ndrives: {coulomb_friction: -0.01}\n");
  const std::string message = config_error_of([&] { load_plant_config(file); });
  EXPECT_NE(message.find("negative_plant.yaml: drives.coulomb_friction: must be >= 0"),
            std::string::npos)
      << message;
}

TEST(PlantConfigFile, IdealProfileWithDriveEffectsIsRejected) {
  const std::string file =
      write_plant_file("ideal_with_drives.yaml", "profile: ideal\nencoder: {seed: 3}\n");
  const std::string message = config_error_of([&] { load_plant_config(file); });
  EXPECT_NE(message.find("ideal_with_drives.yaml: encoder: profile ideal has no drive effects"),
            std::string::npos)
      << message;
}

TEST(PlantConfigFile, BacklashNeedsTheTwoMassGear) {
  const std::string file =
      write_plant_file("rigid_backlash.yaml", "profile: with_drives\ndrives: {backlash: 1.0e-3}\n");
  const std::string message = config_error_of([&] { load_plant_config(file); });
  EXPECT_NE(message.find("rigid_backlash.yaml: drives.backlash: needs the two-mass gear"),
            std::string::npos)
      << message;
}

TEST(PlantConfigFile, UnknownProfileIsRejected) {
  const std::string file = write_plant_file("profile_plant.yaml", "profile: realistic\n");
  const std::string message = config_error_of([&] { load_plant_config(file); });
  EXPECT_NE(message.find("profile_plant.yaml: profile: must be one of"), std::string::npos)
      << message;
}

TEST(PlantConfigFile, BadTsOrPoseIsRejectedAtConfigure) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  PlantSimulator plant;
  EXPECT_THROW(plant.configure(model, shipped_plant("ideal"), 0.0, start_pose(model)),
               std::invalid_argument);
  EXPECT_THROW(plant.configure(model, shipped_plant("ideal"), kTs, Eigen::Vector3d(0.5, 0.0, 0.0)),
               std::invalid_argument);
  EXPECT_THROW(plant.configure(model, shipped_plant("ideal"), kTs, Eigen::Vector2d(0.0, 0.0)),
               std::invalid_argument);
}

}  // namespace
}  // namespace pgpc
