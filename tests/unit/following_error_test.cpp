// Following-error supervision (control/following_error.hpp): the window, the time, the latch.

#include <gtest/gtest.h>

#include "control/following_error.hpp"
#include "control/frozen_encoder.hpp"
#include "robot/robot_config.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

SupervisionConfig window(double position, double orientation, double time) {
  SupervisionConfig s;
  s.position_window = position;
  s.orientation_window = orientation;
  s.following_error_time = time;
  return s;
}

TEST(FollowingError, InsideTheWindowNeverFaults) {
  FollowingErrorMonitor m;
  m.configure(window(0.02, 0.1, 0.05), 0.01);
  const Eigen::Vector3d w(0.1, 0.2, 0.0);
  for (std::uint64_t k = 0; k < 1000; ++k) {
    EXPECT_EQ(m.check(k, w + Eigen::Vector3d(0.0199, 0.0, 0.099), w),
              FollowingErrorStatus::kInside);
  }
  EXPECT_FALSE(m.faulted());
  EXPECT_NEAR(m.max_position_error(), 0.0199, 1e-15);
}

TEST(FollowingError, OutsideForTheTimeFaultsAtTheSampleThatCompletesIt) {
  FollowingErrorMonitor m;
  m.configure(window(0.02, 0.1, 0.05), 0.01);  // 5 samples
  const Eigen::Vector3d w = Eigen::Vector3d::Zero(), out(0.025, 0.0, 0.0);
  EXPECT_EQ(m.check(10, out, w), FollowingErrorStatus::kOutside);
  EXPECT_EQ(m.check(11, w, w), FollowingErrorStatus::kInside);  // back inside: the count restarts
  for (std::uint64_t k = 12; k < 16; ++k)
    EXPECT_EQ(m.check(k, out, w), FollowingErrorStatus::kOutside);
  EXPECT_EQ(m.check(16, out, w), FollowingErrorStatus::kFault);
  EXPECT_EQ(m.fault_sample(), 16u);
  EXPECT_DOUBLE_EQ(m.fault_position_error(), 0.025);
  // Latched: back inside does not clear it.
  EXPECT_EQ(m.check(17, w, w), FollowingErrorStatus::kFault);
  EXPECT_NE(m.describe().find("following error at sample 16 (t = 0.160 s): position error 25 mm "
                              "> window 20 mm for 0.050 s"),
            std::string::npos)
      << m.describe();
}

TEST(FollowingError, TheOrientationHasItsOwnWindowAndTimeZeroFaultsAtOnce) {
  FollowingErrorMonitor m;
  m.configure(window(0.02, 0.1, 0.0), 0.01);
  const Eigen::Vector3d w = Eigen::Vector3d::Zero();
  EXPECT_EQ(m.check(3, Eigen::Vector3d(0.0, 0.0, 0.12), w), FollowingErrorStatus::kFault);
  EXPECT_NE(m.describe().find("orientation error 120 mrad > window 100 mrad"), std::string::npos)
      << m.describe();
}

TEST(FollowingError, ANonFiniteEstimateIsOutsideTheWindow) {
  FollowingErrorMonitor m;
  m.configure(window(0.02, 0.1, 0.0), 0.01);
  EXPECT_EQ(m.check(0, Eigen::Vector3d(std::nan(""), 0.0, 0.0), Eigen::Vector3d::Zero()),
            FollowingErrorStatus::kFault);
}

TEST(FollowingError, SwitchedOffItOnlyMeasures) {
  SupervisionConfig s = window(0.02, 0.1, 0.0);
  s.following_error = false;
  FollowingErrorMonitor m;
  m.configure(s, 0.01);
  EXPECT_EQ(m.check(0, Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d::Zero()),
            FollowingErrorStatus::kInside);
  EXPECT_FALSE(m.faulted());
  EXPECT_DOUBLE_EQ(m.max_position_error(), 1.0);
}

}  // namespace
}  // namespace pgpc

namespace pgpc {
namespace {

TEST(FrozenEncoder, AnEncoderThatStopsCountingWhileTheModelSaysItMovesFaultsNamingTheDrive) {
  const RobotModel model(
      load_robot_description(test::source_path("config/robots/planar_4rrr.yaml")));
  SupervisionConfig s;  // 0.02 s, 20 steps of 2.4e-6 rad
  FrozenEncoderMonitor m;
  m.configure(model, s, 0.01);
  Eigen::Vector4d q1(0.1, 0.2, 0.3, 0.4);
  const Eigen::Vector4d moving(1e-4, -1e-4, 1e-4, -1e-4);  // per sample [rad]
  std::uint64_t k = 0;
  for (; k < 10; ++k, q1 += moving) EXPECT_FALSE(m.check(k, q1, moving)) << k;
  // Drive 2 sticks; the others go on.
  std::uint64_t fault_at = 0;
  for (; k < 30 && !m.faulted(); ++k) {
    q1(0) += moving(0);
    q1(1) += moving(1);
    q1(3) += moving(3);
    if (m.check(k, q1, moving)) fault_at = k;
  }
  ASSERT_TRUE(m.faulted());
  EXPECT_EQ(m.fault_drive(), 2);
  EXPECT_EQ(fault_at, 12u);  // 2 held samples (0.02 s) after the last change, read at sample 10
  EXPECT_NE(m.describe().find("frozen encoder: drive 2 (0-based)"), std::string::npos)
      << m.describe();
}

TEST(FrozenEncoder, AtRestOrUnderAPureNullSpacePreloadNothingFaults) {
  const RobotModel model(
      load_robot_description(test::source_path("config/robots/planar_4rrr.yaml")));
  FrozenEncoderMonitor m;
  m.configure(model, SupervisionConfig{}, 0.01);
  const Eigen::Vector4d q1(0.1, 0.2, 0.3, 0.4);
  // The readings hold, and the model predicts motion below the threshold in total.
  for (std::uint64_t k = 0; k < 1000; ++k) {
    EXPECT_FALSE(m.check(k, q1, Eigen::Vector4d::Constant(1e-12))) << k;
  }
}

}  // namespace
}  // namespace pgpc
