// Planned trajectories: time laws, path geometry, sampling, preview windows, and the checks
// that stop a bad trajectory before anything moves.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "config/config_node.hpp"
#include "malloc_counter.hpp"
#include "robot/pose_check.hpp"
#include "test_robots.hpp"
#include "trajectory/trajectory.hpp"

namespace pgpc {
namespace {

using test::load_shipped_robot;
using test::source_path;

constexpr double kTs = 1e-3;  // fine sampling for the finite-difference recipes [s]

std::string write_file(const std::string& name, const std::string& text) {
  const std::string file = ::testing::TempDir() + name;
  std::ofstream(file) << text;
  return file;
}

Trajectory plan_file(const std::string& file, const RobotModel& model, double Ts) {
  return Trajectory::plan(load_trajectory_config(file, model.dof()), model, Ts);
}

std::string rejection(const std::string& file, const RobotModel& model, double Ts) {
  try {
    plan_file(file, model, Ts);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << file << ": expected a ConfigError";
  return "";
}

std::string config_rejection(const std::string& file, int dof) {
  try {
    load_trajectory_config(file, dof);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << file << ": expected a ConfigError";
  return "";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// Time and 3-DOF pose out of "...: t = 1.230 s, x = [0.0712, 0.0100, 0.0000]: ...".
bool parse_time_and_pose(const std::string& message, double& t, Eigen::Vector3d& x) {
  const std::size_t at = message.find("t = ");
  if (at == std::string::npos) return false;
  return std::sscanf(message.c_str() + at, "t = %lf s, x = [%lf, %lf, %lf]", &t, &x(0), &x(1),
                     &x(2)) == 4;
}

/// min_i |sin(q2_i - q1_i)| and its arm, computed here from the inverse kinematics.
std::pair<double, int> leg_measure(const RobotModel& model, const Eigen::VectorXd& x) {
  Eigen::VectorXd q1(model.arm_count()), q2(model.arm_count());
  EXPECT_TRUE(model.inverse_kinematics(x, q1, q2));
  Eigen::Index arm = 0;
  const double measure = (q2 - q1).array().sin().abs().minCoeff(&arm);
  return {measure, static_cast<int>(arm)};
}

/// A line rest to rest from home to `to` over 1 s, quintic: x(t) = to * sigma(t).
Eigen::Vector3d quintic_line(const Eigen::Vector3d& to, double t) {
  return to * evaluate_time_law(TimeLaw::kQuintic, t).sigma;
}

// ---------------------------------------------------------------------------------------------
// Time laws

TEST(TrajectoryTimeLaw, DerivativesMatchFiniteDifferencesAndVanishAtBothEnds) {
  const double h = 1e-6;
  for (TimeLaw law : {TimeLaw::kQuintic, TimeLaw::kSeptic}) {
    for (double tau = 0.05; tau < 1.0; tau += 0.05) {
      const TimeLawSample s = evaluate_time_law(law, tau);
      const TimeLawSample p = evaluate_time_law(law, tau + h), m = evaluate_time_law(law, tau - h);
      EXPECT_NEAR((p.sigma - m.sigma) / (2 * h), s.dsigma, 1e-7);
      EXPECT_NEAR((p.dsigma - m.dsigma) / (2 * h), s.ddsigma, 1e-6);
      EXPECT_GT(s.dsigma, 0.0);  // monotone: the path is never run backwards
    }
    for (double tau : {0.0, 1.0}) {
      const TimeLawSample s = evaluate_time_law(law, tau);
      EXPECT_EQ(s.sigma, tau);
      EXPECT_EQ(s.dsigma, 0.0);
      EXPECT_EQ(s.ddsigma, 0.0);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Path geometry

TEST(TrajectoryPathSegment, WaypointSplinePassesThroughEveryPointAndIsTwiceDifferentiable) {
  const Eigen::Vector3d start(0.0, 0.0, 0.0);
  const std::vector<Eigen::VectorXd> points = {Eigen::Vector3d(0.02, 0.01, 0.1),
                                               Eigen::Vector3d(0.0, 0.03, -0.05),
                                               Eigen::Vector3d(-0.01, 0.0, 0.0)};
  const double L = 0.1;
  const PathSegment seg = PathSegment::waypoints(start, points, L);

  // Knots by an independent route: the normalised cumulative chord length.
  std::vector<Eigen::Vector3d> all = {start};
  for (const auto& p : points) all.push_back(p);
  std::vector<double> knots = {0.0};
  for (std::size_t j = 1; j < all.size(); ++j) {
    Eigen::Vector3d d = all[j] - all[j - 1];
    d(2) *= L;
    knots.push_back(knots.back() + d.norm());
  }
  for (double& u : knots) u /= knots.back();

  Eigen::VectorXd p(3), dp(3), ddp(3), p2(3), dp2(3), ddp2(3);
  for (std::size_t j = 0; j < all.size(); ++j) {
    seg.evaluate(knots[j], p, dp, ddp);
    EXPECT_LT((p - all[j]).norm(), 1e-15) << "knot " << j;
  }
  // Natural ends: no curvature at the start and the end.
  seg.evaluate(0.0, p, dp, ddp);
  EXPECT_LT(ddp.norm(), 1e-12);
  seg.evaluate(1.0, p, dp, ddp);
  EXPECT_LT(ddp.norm(), 1e-12);
  // C2 at the interior knots: first and second derivatives agree from both sides.
  const double e = 1e-9;
  for (std::size_t j = 1; j + 1 < all.size(); ++j) {
    seg.evaluate(knots[j] - e, p, dp, ddp);
    seg.evaluate(knots[j] + e, p2, dp2, ddp2);
    EXPECT_LT((dp - dp2).norm(), 1e-6 * (1.0 + dp.norm())) << "knot " << j;
    EXPECT_LT((ddp - ddp2).norm(), 1e-5 * (1.0 + ddp.norm())) << "knot " << j;
  }
}

TEST(TrajectoryPathSegment, ArcKeepsItsRadiusAndEndsAfterItsSweep) {
  const Eigen::Vector3d start(0.03, 0.01, 0.2);
  const Eigen::Vector2d center(0.01, 0.01);
  const PathSegment seg = PathSegment::arc(start, center, -2.0, -0.1);
  Eigen::VectorXd p(3), dp(3), ddp(3);
  for (double s = 0.0; s <= 1.0; s += 0.125) {
    seg.evaluate(s, p, dp, ddp);
    EXPECT_NEAR((p.head<2>() - center).norm(), 0.02, 1e-15);
    EXPECT_NEAR(p(2), 0.2 + s * (-0.1 - 0.2), 1e-15);
  }
  EXPECT_LT(
      (seg.end().head<2>() - (center + 0.02 * Eigen::Vector2d(std::cos(-2.0), std::sin(-2.0))))
          .norm(),
      1e-15);
}

// ---------------------------------------------------------------------------------------------
// The shipped trajectories on their robots

struct Shipped {
  std::string robot;
  std::string trajectory;
  double max_peak_speed;  ///< [m/s]: decimetres in a second on the laboratory robot
};

void PrintTo(const Shipped& s, std::ostream* os) { *os << s.trajectory << " on " << s.robot; }

std::string shipped_name(const ::testing::TestParamInfo<Shipped>& info) {
  return info.param.trajectory + "_on_" + info.param.robot;
}

class ShippedTrajectoryTest : public ::testing::TestWithParam<Shipped> {
 protected:
  RobotModel model_ = load_shipped_robot(GetParam().robot);
  TrajectoryConfig config_ = load_trajectory_config(
      source_path("config/trajectories/" + GetParam().trajectory + ".yaml"), model_.dof());

  Trajectory plan(TimeLaw law) const {
    TrajectoryConfig c = config_;
    c.time_law = law;
    return Trajectory::plan(c, model_, kTs);
  }
};

TEST_P(ShippedTrajectoryTest, ValidatesWithinTheRobotsMargins) {
  const Trajectory traj = Trajectory::plan(config_, model_, kTs);
  const RobotDescription& d = model_.description();
  EXPECT_GE(traj.summary().min_leg_singularity, d.leg_singularity_margin);
  EXPECT_GE(traj.summary().min_actuation_singularity, d.actuation_singularity_margin);
  EXPECT_GE(traj.duration(), 2.0);
  EXPECT_LE(traj.duration(), 12.0);
  EXPECT_GT(traj.summary().peak_speed, 0.02);
  EXPECT_LT(traj.summary().peak_speed, GetParam().max_peak_speed);
  // Also at the coarse sample periods a controller may use.
  for (double Ts : {0.002, 0.005, 0.01, 0.02})
    EXPECT_NO_THROW(Trajectory::plan(config_, model_, Ts));
}

// Central differences: (x_{k+1} - x_{k-1}) / (2 Ts) = x'_k + Ts^2 / 6 x'''(xi), xi in the
// stencil. The bound on x''' over the stencil is read off the sampled accelerations next to
// sample k; a factor 2 covers sampling the maximum.
TEST_P(ShippedTrajectoryTest, VelocityMatchesCentralDifferencesOfPosition) {
  for (TimeLaw law : {TimeLaw::kQuintic, TimeLaw::kSeptic}) {
    const Trajectory traj = plan(law);
    for (int k = 1; k + 2 < traj.sample_count(); ++k) {  // the last interval may be short
      const double jerk = std::max((traj.acceleration(k + 1) - traj.acceleration(k)).norm(),
                                   (traj.acceleration(k) - traj.acceleration(k - 1)).norm()) /
                          kTs;
      const double tolerance = 2.0 * kTs * kTs / 6.0 * jerk + 1e-12;
      const Eigen::VectorXd fd = (traj.pose(k + 1) - traj.pose(k - 1)) / (2.0 * kTs);
      ASSERT_LT((fd - traj.velocity(k)).norm(), tolerance) << "t = " << traj.time(k);
    }
  }
}

// (v_{k+1} - v_{k-1}) / (2 Ts) = x''_k + Ts^2 / 6 x''''(xi), with x'''' bounded by the second
// differences of the sampled accelerations around k. Where the jerk jumps inside the stencil
// (quintic segment joins, interior spline knots) the error is O(Ts), and so is that bound:
// a jump dj at t_k + d gives an error dj (Ts - |d|)^2 / (4 Ts) and a second difference
// dj (Ts - |d|), so the same recipe holds there without a special case.
TEST_P(ShippedTrajectoryTest, AccelerationMatchesCentralDifferencesOfVelocity) {
  for (TimeLaw law : {TimeLaw::kQuintic, TimeLaw::kSeptic}) {
    const Trajectory traj = plan(law);
    const auto second_difference = [&](int k) {
      return (traj.acceleration(k + 1) - 2.0 * traj.acceleration(k) + traj.acceleration(k - 1))
          .norm();
    };
    for (int k = 2; k + 3 < traj.sample_count(); ++k) {
      const double snap =
          std::max({second_difference(k - 1), second_difference(k), second_difference(k + 1)}) /
          (kTs * kTs);
      const double tolerance = 2.0 * kTs * kTs / 6.0 * snap + 1e-10;
      const Eigen::VectorXd fd = (traj.velocity(k + 1) - traj.velocity(k - 1)) / (2.0 * kTs);
      ASSERT_LT((fd - traj.acceleration(k)).norm(), tolerance) << "t = " << traj.time(k);
    }
  }
}

TEST_P(ShippedTrajectoryTest, AccelerationIsContinuousAcrossSegmentJoins) {
  const Trajectory traj = plan(TimeLaw::kQuintic);
  const int n = traj.dof();
  double jerk = 0.0;
  for (int k = 0; k + 2 < traj.sample_count(); ++k) {
    jerk = std::max(jerk, (traj.acceleration(k + 1) - traj.acceleration(k)).norm() / kTs);
  }
  const double e = 1e-7;
  Eigen::VectorXd x0(n), v0(n), a0(n), x1(n), v1(n), a1(n);
  for (double t_join : traj.segment_end_times()) {
    traj.state_at(t_join - e, x0, v0, a0);
    traj.state_at(t_join + e, x1, v1, a1);
    EXPECT_LT((x1 - x0).norm(), 1e-12) << "t = " << t_join;
    EXPECT_LT((a1 - a0).norm(), 2.0 * 2.0 * e * jerk + 1e-12) << "t = " << t_join;
    // Rest to rest: the join itself is at rest.
    traj.state_at(t_join, x0, v0, a0);
    EXPECT_LT(v0.norm(), 1e-15) << "t = " << t_join;
    EXPECT_LT(a0.norm(), 1e-15) << "t = " << t_join;
  }
}

TEST_P(ShippedTrajectoryTest, RestsAtTheStartAndHoldsTheEndPoint) {
  const Trajectory traj = plan(TimeLaw::kQuintic);
  const int K = traj.sample_count();
  EXPECT_EQ(K, static_cast<int>(std::lround(traj.duration() / kTs)) + 1);
  EXPECT_TRUE(traj.pose(0).isApprox(config_.start, 0.0));
  EXPECT_TRUE(traj.velocity(0).isZero(0.0));
  EXPECT_TRUE(traj.acceleration(0).isZero(0.0));
  EXPECT_DOUBLE_EQ(traj.time(K - 1), traj.duration());
  EXPECT_TRUE(traj.velocity(K - 1).isZero(0.0));
  EXPECT_TRUE(traj.acceleration(K - 1).isZero(0.0));
  EXPECT_LT(traj.pose(K - 1).norm(), 1e-15);  // every shipped trajectory ends at home
  for (int k : {K, K + 1, K + 1000}) {
    EXPECT_TRUE(traj.pose(k).isApprox(traj.pose(K - 1), 0.0));
    EXPECT_TRUE(traj.velocity(k).isZero(0.0));
    EXPECT_TRUE(traj.acceleration(k).isZero(0.0));
  }
  EXPECT_TRUE(traj.pose(-5).isApprox(traj.pose(0), 0.0));
}

INSTANTIATE_TEST_SUITE_P(OnTheirRobots, ShippedTrajectoryTest,
                         ::testing::Values(Shipped{"planar_4rrr", "default", 1.0},
                                           Shipped{"planar_4rrr", "slow", 0.5},
                                           Shipped{"planar_4rrr_small", "small_default", 0.1},
                                           Shipped{"planar_4rrr_small", "small_short", 0.1},
                                           Shipped{"planar_3rrr", "small_default", 0.1},
                                           Shipped{"planar_4rrr_small", "small_slow", 0.05},
                                           Shipped{"planar_3rrr", "small_slow", 0.05},
                                           Shipped{"planar_point_3rr", "default_point", 0.1}),
                         shipped_name);

TEST(Trajectory, SlowTrajectoryIsTheDefaultPathAtHalfTheSpeed) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const Trajectory fast = plan_file(source_path("config/trajectories/default.yaml"), model, 0.01);
  const Trajectory slow = plan_file(source_path("config/trajectories/slow.yaml"), model, 0.02);
  ASSERT_EQ(slow.sample_count(), fast.sample_count());
  EXPECT_DOUBLE_EQ(slow.duration(), 2.0 * fast.duration());
  for (int k = 0; k < fast.sample_count(); ++k) {
    ASSERT_LT((slow.pose(k) - fast.pose(k)).norm(), 1e-12);
    ASSERT_LT((2.0 * slow.velocity(k) - fast.velocity(k)).norm(), 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// Sampling and the preview window

TEST(Trajectory, DurationThatIsNotAMultipleOfTsStillEndsAtTheEndPoint) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const std::string file =
      write_file("odd_duration.yaml",
                 "name: odd\nstart: [0, 0, 0]\n"
                 "segments:\n  - {type: line, to: [0.01, 0.02, 0.05], duration: 1.037}\n");
  const Trajectory traj = plan_file(file, model, 0.01);
  EXPECT_EQ(traj.sample_count(), 105);
  EXPECT_DOUBLE_EQ(traj.time(103), 1.03);
  EXPECT_DOUBLE_EQ(traj.time(104), 1.037);
  EXPECT_LT((traj.pose(104) - Eigen::Vector3d(0.01, 0.02, 0.05)).norm(), 1e-15);
  EXPECT_TRUE(traj.velocity(104).isZero(0.0));
}

TEST(Trajectory, PreviewWindowStacksTheNextPosesAndHoldsTheEndPoint) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const Trajectory traj = plan_file(source_path("config/trajectories/default.yaml"), model, 0.01);
  const int K = traj.sample_count(), n = traj.dof(), N = 20;
  Eigen::VectorXd w(N * n);

  traj.preview_window(100, N, w);
  for (int j = 0; j < N; ++j) {
    EXPECT_TRUE(w.segment(j * n, n).isApprox(traj.pose(101 + j), 0.0)) << "block " << j;
  }

  traj.preview_window(K - 5, N, w);  // 4 samples left, then the hold
  for (int j = 0; j < N; ++j) {
    const int k = std::min(K - 4 + j, K - 1);
    EXPECT_TRUE(w.segment(j * n, n).isApprox(traj.pose(k), 0.0)) << "block " << j;
  }
  traj.preview_window(K + 50, N, w);
  for (int j = 0; j < N; ++j) {
    EXPECT_TRUE(w.segment(j * n, n).isApprox(traj.pose(K - 1), 0.0)) << "block " << j;
  }
}

TEST(Trajectory, PreviewWindowAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const Trajectory traj = plan_file(source_path("config/trajectories/default.yaml"), model, 0.01);
  const int n = traj.dof(), N = 30;
  Eigen::VectorXd w(N * n), x(n), dx(n), ddx(n);
  double sum = 0.0;
  {
    test::MallocCounter counter;
    for (int k = 0; k < traj.sample_count() + 50; ++k) {
      traj.preview_window(k, N, w);
      traj.state_at(k * 0.01, x, dx, ddx);
      sum += w.sum() + traj.pose(k).sum() + x.sum();
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sum));
}

// ---------------------------------------------------------------------------------------------
// Rejected before anything moves

TEST(Trajectory, PathNearALegSingularityIsRejectedNamingTheTimeAndThePoint) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  const std::string file = write_file("near_leg_singularity.yaml",
                                      "name: stretch\nstart: [0, 0, 0]\nsegments:\n"
                                      "  - {type: line, to: [0.16, 0, 0], duration: 1}\n");
  const double Ts = 0.01;
  const std::string message = rejection(file, model, Ts);
  EXPECT_TRUE(contains(message, "near_leg_singularity.yaml: segments[0] (line): t = ")) << message;
  EXPECT_TRUE(contains(message, "leg singularity measure")) << message;
  EXPECT_TRUE(contains(message, " < margin 0.15 (arm")) << message;
  // The measure is printed with the digits that tell it from the margin.
  double printed = 0.0;
  ASSERT_EQ(std::sscanf(message.c_str() + message.find("measure ") + 8, "%lf", &printed), 1)
      << message;
  EXPECT_LT(printed, 0.15) << message;

  double t = 0.0;
  Eigen::Vector3d x;
  ASSERT_TRUE(parse_time_and_pose(message, t, x)) << message;
  const Eigen::Vector3d on_path = quintic_line(Eigen::Vector3d(0.16, 0, 0), t);
  EXPECT_LT((x - on_path).norm(), 1e-4) << message;  // the message rounds to 0.1 mm
  // It is the first point checked that breaks the margin: the check before it passes.
  const auto [measure, arm] = leg_measure(model, on_path);
  EXPECT_LT(measure, 0.15);
  EXPECT_GE(leg_measure(model, quintic_line(Eigen::Vector3d(0.16, 0, 0), t - Ts / 5)).first, 0.15);
  EXPECT_TRUE(contains(message, "(arm " + std::to_string(arm) + ")")) << message;
}

TEST(Trajectory, PathThroughASingularityIsRefusedNamingTheSegment) {
  // Two segments that are fine, then a line that stretches a leg: the third segment is named.
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const std::string file = write_file("through_singularity.yaml",
                                      "name: stretch\nstart: [0, 0, 0]\nsegments:\n"
                                      "  - {type: line, to: [0.1, 0, 0], duration: 1}\n"
                                      "  - {type: dwell, duration: 0.5}\n"
                                      "  - {type: line, to: [0.4, 0, 0], duration: 1}\n");
  const std::string message = rejection(file, model, 0.01);
  EXPECT_TRUE(contains(message, "through_singularity.yaml: segments[2] (line): t = ")) << message;
  EXPECT_TRUE(contains(message, "singularity measure")) << message;
  EXPECT_TRUE(contains(message, "on robot 'planar_4rrr'")) << message;
}

TEST(PoseCheck, AMeasureAndItsBoundArePrintedWithDigitsThatDiffer) {
  EXPECT_EQ(compare_text(0.1499999, "<", "margin", 0.15), "0.1499999 < margin 0.15");
  EXPECT_EQ(compare_text(0.08, "<", "margin", 0.15), "0.08 < margin 0.15");
  EXPECT_EQ(compare_text(0.15, "<", "margin", 0.15), "0.15 < margin 0.15");  // equal stays equal
}

TEST(Trajectory, SingularityBetweenSamplesIsCaught) {
  // Out to 0.16 m and back within one sample period: both samples are at home.
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  const std::string file = write_file("between_samples.yaml",
                                      "name: spike\nstart: [0, 0, 0]\nsegments:\n"
                                      "  - {type: line, to: [0.16, 0, 0], duration: 0.5}\n"
                                      "  - {type: line, to: [0, 0, 0], duration: 0.5}\n");
  const std::string message = rejection(file, model, 1.0);
  double t = 0.0;
  Eigen::Vector3d x;
  ASSERT_TRUE(parse_time_and_pose(message, t, x)) << message;
  EXPECT_GT(t, 0.0) << message;  // found between the samples at t = 0 and t = 1 s
  EXPECT_LT(t, 1.0) << message;
  EXPECT_GT(x(0), 0.14) << message;
}

TEST(Trajectory, StartOutsideTheWorkspaceIsRejectedNamingTheTimeAndThePoint) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  const std::string file = write_file(
      "outside.yaml",
      "name: out\nstart: [0.3, 0, 0]\nsegments:\n  - {type: line, to: [0, 0, 0], duration: 1}\n");
  const std::string message = rejection(file, model, 0.01);
  EXPECT_TRUE(contains(message,
                       "outside.yaml: segments[0] (line): t = 0.000 s, "
                       "x = [0.3000, 0.0000, 0.0000]: outside the workspace"))
      << message;
}

TEST(Trajectory, PathLeavingTheWorkspaceIsRejectedNamingTheTimeAndThePoint) {
  // Margins 0, so that it is the workspace boundary, not the margin before it, that stops it.
  RobotDescription d = load_robot_description(source_path("config/robots/planar_4rrr_small.yaml"));
  d.leg_singularity_margin = 0.0;
  d.actuation_singularity_margin = 0.0;
  const RobotModel model(d);
  const std::string file = write_file(
      "leaves_workspace.yaml",
      "name: away\nstart: [0, 0, 0]\nsegments:\n  - {type: line, to: [0.3, 0, 0], duration: 1}\n");
  const double Ts = 0.01;
  const std::string message = rejection(file, model, Ts);
  EXPECT_TRUE(contains(message, "leaves_workspace.yaml: segments[0] (line): t = ")) << message;
  EXPECT_TRUE(contains(message, "outside the workspace: arm ")) << message;

  double t = 0.0;
  Eigen::Vector3d x;
  ASSERT_TRUE(parse_time_and_pose(message, t, x)) << message;
  EXPECT_GT(t, 0.0);
  EXPECT_LT((x - quintic_line(Eigen::Vector3d(0.3, 0, 0), t)).norm(), 1e-4) << message;
  Eigen::VectorXd q1(4), q2(4);
  EXPECT_FALSE(model.inverse_kinematics(quintic_line(Eigen::Vector3d(0.3, 0, 0), t), q1, q2));
  EXPECT_TRUE(
      model.inverse_kinematics(quintic_line(Eigen::Vector3d(0.3, 0, 0), t - Ts / 5), q1, q2));
}

TEST(Trajectory, ArcStartingAtItsCentreIsRejectedNamingTheKey) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  const std::string file = write_file("arc_at_centre.yaml",
                                      "name: arc\nstart: [0, 0, 0]\nsegments:\n"
                                      "  - {type: dwell, duration: 0.5}\n"
                                      "  - {type: arc, center: [0, 0], sweep: 1, duration: 1}\n");
  EXPECT_TRUE(contains(rejection(file, model, 0.01), "arc_at_centre.yaml: segments[1].center: "));
}

TEST(Trajectory, NonPositiveSamplePeriodIsRejected) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const std::string file = source_path("config/trajectories/default.yaml");
  for (double Ts : {0.0, -0.01, std::nan("")}) {
    EXPECT_TRUE(contains(rejection(file, model, Ts), "default.yaml: sample period Ts must be > 0"));
  }
}

TEST(Trajectory, TrajectoryForAnotherDofIsRejected) {
  const RobotModel point = load_shipped_robot("planar_point_3rr");
  const TrajectoryConfig config =
      load_trajectory_config(source_path("config/trajectories/default.yaml"), 3);
  try {
    Trajectory::plan(config, point, 0.01);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "3-DOF platform")) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Strict file format

TEST(TrajectoryConfig, ShippedFilesReadAsWritten) {
  const TrajectoryConfig c =
      load_trajectory_config(source_path("config/trajectories/default.yaml"), 3);
  EXPECT_EQ(c.name, "default");
  EXPECT_EQ(c.time_law, TimeLaw::kQuintic);
  ASSERT_EQ(c.segments.size(), 6u);
  EXPECT_EQ(c.segments[1].kind, SegmentKind::kArc);
  ASSERT_TRUE(c.segments[1].phi_to.has_value());
  EXPECT_DOUBLE_EQ(*c.segments[1].phi_to, 0.15);
  EXPECT_EQ(c.segments[3].points.size(), 3u);
  EXPECT_DOUBLE_EQ(c.total_duration(), 5.7);
}

TEST(TrajectoryConfig, UnknownKeyIsRejectedNamingTheKey) {
  const std::string file =
      write_file("typo_segment.yaml",
                 "name: typo\nstart: [0, 0, 0]\nsegments:\n"
                 "  - {type: dwell, duration: 1}\n"
                 "  - {type: line, to: [0.01, 0, 0], duration: 1, speed: 2}\n");
  const std::string message = config_rejection(file, 3);
  EXPECT_TRUE(contains(message, "typo_segment.yaml: segments[1].speed: unknown key")) << message;

  const std::string top = write_file("typo_top.yaml",
                                     "name: typo\nstart: [0, 0, 0]\ntimelaw: septic\n"
                                     "segments:\n  - {type: dwell, duration: 1}\n");
  EXPECT_TRUE(contains(config_rejection(top, 3), "typo_top.yaml: timelaw: unknown key"));
}

TEST(TrajectoryConfig, NegativeDurationIsRejectedNamingTheKey) {
  const std::string file = write_file("negative_duration.yaml",
                                      "name: back\nstart: [0, 0, 0]\nsegments:\n"
                                      "  - {type: line, to: [0.01, 0, 0], duration: -1}\n");
  const std::string message = config_rejection(file, 3);
  EXPECT_TRUE(contains(message, "negative_duration.yaml: segments[0].duration: must be > 0"))
      << message;
}

TEST(TrajectoryConfig, WaypointOfTheWrongSizeIsRejectedNamingThePoint) {
  const std::string file =
      write_file("short_point.yaml",
                 "name: short\nstart: [0, 0, 0]\nsegments:\n"
                 "  - {type: waypoints, points: [[0.01, 0, 0], [0.02, 0]], duration: 1}\n");
  const std::string message = config_rejection(file, 3);
  EXPECT_TRUE(
      contains(message, "short_point.yaml: segments[0].points[1]: expected 3 numbers, got 2"))
      << message;
}

TEST(TrajectoryConfig, RotationOnAPointPlatformIsRejected) {
  const std::string file =
      write_file("point_phi.yaml",
                 "name: p\nstart: [0.01, 0]\nsegments:\n"
                 "  - {type: arc, center: [0, 0], sweep: 1, phi_to: 0.1, duration: 1}\n");
  EXPECT_TRUE(
      contains(config_rejection(file, 2), "point_phi.yaml: segments[0].phi_to: only a 3-DOF"));
}

TEST(TrajectoryConfig, OverlongTrajectoryIsRejected) {
  const std::string file =
      write_file("overlong.yaml",
                 "name: long\nstart: [0, 0, 0]\nsegments:\n"
                 "  - {type: dwell, duration: 400}\n  - {type: dwell, duration: 400}\n");
  EXPECT_TRUE(contains(config_rejection(file, 3), "overlong.yaml: segments: total duration"));
}

TEST(TrajectoryConfig, UnknownSegmentTypeIsRejectedNamingTheKey) {
  const std::string file = write_file(
      "bad_type.yaml", "name: t\nstart: [0, 0, 0]\nsegments:\n  - {type: spiral, duration: 1}\n");
  EXPECT_TRUE(
      contains(config_rejection(file, 3), "bad_type.yaml: segments[0].type: must be one of"));
}

}  // namespace
}  // namespace pgpc
