// Drive allocation (17), antibacklash and limits.

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "control/drive_allocation.hpp"
#include "malloc_counter.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

using test::load_shipped_robot;
using test::test_pose;

Eigen::MatrixXd actuation_at(const RobotModel& model, const Eigen::VectorXd& x) {
  Eigen::VectorXd s(model.coordinate_count());
  Eigen::MatrixXd R(model.coordinate_count(), model.dof());
  EXPECT_TRUE(model.physical_coordinates(x, s));
  EXPECT_TRUE(model.null_space_basis(s, R));
  return R.middleRows(model.dof(), model.arm_count()).transpose();  // R^T T = R_q1^T
}

Eigen::VectorXd alternating_signs(int m) {
  Eigen::VectorXd s(m);
  for (int i = 0; i < m; ++i) s(i) = i % 2 == 0 ? 1.0 : -1.0;
  return s;
}

class AllocationTest : public ::testing::TestWithParam<std::string> {};

TEST_P(AllocationTest, AllocationReproducesTheGeneralizedForce) {
  const RobotModel model = load_shipped_robot(GetParam());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> p(-0.02, 0.02), f(-0.5, 0.5);
  for (const bool weighted : {false, true}) {
    AllocationSettings s;
    s.weighted = weighted;
    s.weights = Eigen::VectorXd::LinSpaced(model.arm_count(), 1.0, 3.0);
    DriveAllocator alloc;
    alloc.configure(model, s, 0.01);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::MatrixXd RtT = actuation_at(model, test_pose(model, p(rng), p(rng), 5 * p(rng)));
      Eigen::VectorXd FM(model.dof());
      for (int i = 0; i < model.dof(); ++i) FM(i) = f(rng);
      AllocationResult r;
      ASSERT_EQ(alloc.allocate(RtT, FM, Eigen::VectorXd::Zero(model.arm_count()), r),
                AllocationStatus::kOk);
      EXPECT_LT((RtT * r.torque - FM).norm(), 1e-10);
      if (!weighted) {  // minimum norm: the pseudo-inverse solution
        const Eigen::VectorXd pinv = RtT.completeOrthogonalDecomposition().solve(FM);
        EXPECT_LT((r.torque - pinv).norm(), 1e-10 * (1.0 + pinv.norm()));
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, AllocationTest,
                         ::testing::ValuesIn(test::shipped_robot_names()));

// With one redundant drive the null space is a line u = u_p + n z, and each sign condition
// s_i (u_p,i + n_i z) >= tau_min is a half-line in z: the admissible preloads form an interval,
// and the minimum-norm admissible solution is the point of that interval nearest the
// unconstrained optimum.
TEST(Antibacklash, OneRedundantDriveMatchesTheClosedFormInterval) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  AllocationSettings s;
  s.antibacklash = true;
  s.signs = alternating_signs(4);
  s.tau_min = 0.05;
  DriveAllocator alloc;
  alloc.configure(model, s, 0.01);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> p(-0.02, 0.02), f(-0.3, 0.3);
  int checked = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::MatrixXd RtT = actuation_at(model, test_pose(model, p(rng), p(rng), 5 * p(rng)));
    const Eigen::Vector3d FM(f(rng), f(rng), 0.1 * f(rng));
    // Closed form.
    const Eigen::VectorXd up = RtT.completeOrthogonalDecomposition().solve(FM);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(RtT);
    Eigen::VectorXd nvec = lu.kernel().col(0).normalized();
    double lo = -1e300, hi = 1e300;
    for (int i = 0; i < 4; ++i) {
      // s_i up_i + s_i n_i z >= tau_min, and |u_i| <= limit.
      const double a = s.signs(i) * nvec(i), b = s.tau_min - s.signs(i) * up(i);
      const double lim_a = nvec(i), lim_lo = -2.0 - up(i), lim_hi = 2.0 - up(i);
      if (a > 0)
        lo = std::max(lo, b / a);
      else
        hi = std::min(hi, b / a);
      if (lim_a > 0) {
        lo = std::max(lo, lim_lo / lim_a);
        hi = std::min(hi, lim_hi / lim_a);
      } else {
        lo = std::max(lo, lim_hi / lim_a);
        hi = std::min(hi, lim_lo / lim_a);
      }
    }
    AllocationResult r;
    const AllocationStatus status = alloc.allocate(RtT, FM, Eigen::VectorXd::Zero(4), r);
    if (lo > hi) {
      EXPECT_NE(status, AllocationStatus::kOk);
      continue;
    }
    ASSERT_EQ(status, AllocationStatus::kOk);
    const double z = std::clamp(0.0, lo, hi);
    EXPECT_LT((r.torque - (up + z * nvec)).norm(), 1e-9);
    for (int i = 0; i < 4; ++i) EXPECT_GE(s.signs(i) * r.torque(i), s.tau_min - 1e-12);
    EXPECT_LT((RtT * r.torque - FM).norm(), 1e-10);
    ++checked;
  }
  EXPECT_GT(checked, 40);
}

// Where no preload keeps every sign (forces a sign condition cannot follow), the allocation
// maximises the smallest margin min_i s_i u_i over the preloads the limits admit: against a
// fine scan of the null-space line, with FM still exact and the drives below the margin named.
TEST(Antibacklash, WhereTheSignsCannotHoldTheSmallestMarginIsAsLargeAsTheLimitsAllow) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  AllocationSettings s;
  s.antibacklash = true;
  s.signs = alternating_signs(4);
  s.tau_min = 0.3;
  DriveAllocator alloc;
  alloc.configure(model, s, 0.01);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> p(-0.02, 0.02), f(-12.0, 12.0);
  int graceful = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::MatrixXd RtT = actuation_at(model, test_pose(model, p(rng), p(rng), 5 * p(rng)));
    const Eigen::Vector3d FM(f(rng), f(rng), 0.1 * f(rng));
    AllocationResult r;
    if (alloc.allocate(RtT, FM, Eigen::VectorXd::Zero(4), r) != AllocationStatus::kSignInfeasible) {
      continue;
    }
    const Eigen::VectorXd up = RtT.completeOrthogonalDecomposition().solve(FM);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(RtT);
    const Eigen::VectorXd nvec = lu.kernel().col(0).normalized();
    double zl = -1e300, zh = 1e300;
    for (int i = 0; i < 4; ++i) {
      const double a = nvec(i), l = -2.0 - up(i), h = 2.0 - up(i);
      if (a > 0) {
        zl = std::max(zl, l / a);
        zh = std::min(zh, h / a);
      } else {
        zl = std::max(zl, h / a);
        zh = std::min(zh, l / a);
      }
    }
    double best = -1e300;
    for (int j = 0; j <= 20000; ++j) {
      const Eigen::VectorXd u = up + (zl + (zh - zl) * j / 20000.0) * nvec;
      best = std::max(best, s.signs.cwiseProduct(u).minCoeff());
    }
    EXPECT_GE(r.min_margin, best - 1e-6) << "trial " << trial;
    EXPECT_LT(r.min_margin, s.tau_min);
    EXPECT_NEAR(r.min_margin, s.signs.cwiseProduct(r.torque).minCoeff(), 1e-12);
    EXPECT_NE(r.lost_sign, 0u);
    EXPECT_LE(r.torque.cwiseAbs().maxCoeff(), 2.0 + 1e-12);
    EXPECT_LT((RtT * r.torque - FM).norm(), 1e-9);
    ++graceful;
  }
  RecordProperty("infeasible_trials", std::to_string(graceful));
  EXPECT_GT(graceful, 10);
}

// A synthetic five-drive robot (two redundant drives): the QP answer against a brute-force
// search over a fine grid of the two-dimensional null space.
TEST(Antibacklash, TwoRedundantDrivesMatchBruteForce) {
  RobotDescription d =
      load_robot_description(test::source_path("config/robots/planar_4rrr_small.yaml"));
  ArmDescription extra = d.arms[0];
  extra.p_WA = Eigen::Vector2d(0.0, -0.3);
  extra.p_PC = Eigen::Vector2d(0.0, -0.05);
  d.arms.push_back(extra);
  const RobotModel model(d);
  AllocationSettings s;
  s.antibacklash = true;
  s.signs = alternating_signs(5);
  s.tau_min = 0.05;
  DriveAllocator alloc;
  alloc.configure(model, s, 0.01);
  const Eigen::MatrixXd RtT = actuation_at(model, Eigen::Vector3d(0.005, -0.004, 0.02));
  const Eigen::Vector3d FM(0.2, -0.1, 0.01);
  AllocationResult r;
  ASSERT_EQ(alloc.allocate(RtT, FM, Eigen::VectorXd::Zero(5), r), AllocationStatus::kOk);
  // Brute force over the null space.
  const Eigen::VectorXd up = RtT.completeOrthogonalDecomposition().solve(FM);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(RtT);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(lu.kernel());
  const Eigen::MatrixXd N = qr.householderQ() * Eigen::MatrixXd::Identity(5, 2);
  double best = 1e300;
  const double range = 4.0, step = 2e-3;
  for (double a = -range; a <= range; a += step) {
    for (double b = -range; b <= range; b += step) {
      const Eigen::VectorXd u = up + N * Eigen::Vector2d(a, b);
      if ((s.signs.array() * u.array() >= s.tau_min).all() && (u.array().abs() <= 2.0).all()) {
        best = std::min(best, u.norm());
      }
    }
  }
  ASSERT_LT(best, 1e299);
  EXPECT_LE(r.torque.norm(), best + 1e-12);           // the QP is at least as good
  EXPECT_GT(r.torque.norm(), best - 2 * step * 2.0);  // and the grid gets close to it
  for (int i = 0; i < 5; ++i) EXPECT_GE(s.signs(i) * r.torque(i), s.tau_min - 1e-12);
  EXPECT_LT((RtT * r.torque - FM).norm(), 1e-10);
}

TEST(Antibacklash, NonRedundantRobotReportsWhenASignCannotBeKept) {
  const RobotModel model = load_shipped_robot("planar_3rrr");
  AllocationSettings s;
  s.antibacklash = true;
  s.signs = Eigen::Vector3d(1, 1, 1);
  s.tau_min = 0.05;
  DriveAllocator alloc;
  alloc.configure(model, s, 0.01);
  const Eigen::MatrixXd RtT = actuation_at(model, Eigen::Vector3d::Zero());
  const Eigen::Vector3d FM(0.5, 0.0, 0.0);
  const Eigen::VectorXd u = RtT.fullPivLu().solve(FM);
  ASSERT_LT(u.minCoeff(), 0.0);  // the unique solution has a negative drive
  AllocationResult r;
  EXPECT_EQ(alloc.allocate(RtT, FM, Eigen::VectorXd::Zero(3), r),
            AllocationStatus::kSignInfeasible);
  EXPECT_LT((r.torque - u).norm(), 1e-10);  // best admissible: FM exact, within limits
}

TEST(Allocation, ForceBeyondTheLimitsIsScaledDownAndReported) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  DriveAllocator alloc;
  alloc.configure(model, AllocationSettings{}, 0.01);
  const Eigen::MatrixXd RtT = actuation_at(model, Eigen::Vector3d::Zero());
  const Eigen::Vector3d FM(500.0, 0.0, 0.0);
  AllocationResult r;
  EXPECT_EQ(alloc.allocate(RtT, FM, Eigen::VectorXd::Zero(4), r), AllocationStatus::kLimitHit);
  EXPECT_LE(r.torque.cwiseAbs().maxCoeff(), 2.0);
  EXPECT_GT(r.fm_scale, 0.0);
  EXPECT_LT(r.fm_scale, 1.0);
  EXPECT_LT((RtT * r.torque - r.fm_scale * FM).norm(), 1e-6 * FM.norm());
  EXPECT_GT(r.torque.cwiseAbs().maxCoeff(), 2.0 - 1e-6);  // the binding limit is reached
}

TEST(Allocation, NonFiniteForceGivesZeroTorque) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  DriveAllocator alloc;
  alloc.configure(model, AllocationSettings{}, 0.01);
  Eigen::Vector3d FM(0.1, std::nan(""), 0.0);
  AllocationResult r;
  EXPECT_EQ(
      alloc.allocate(actuation_at(model, Eigen::Vector3d::Zero()), FM, Eigen::VectorXd::Zero(4), r),
      AllocationStatus::kNonFinite);
  EXPECT_TRUE(r.torque.isZero(0.0));
}

TEST(Allocation, BadSettingsAreRejected) {
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  AllocationSettings s;
  s.antibacklash = true;
  s.signs = Eigen::Vector3d(1, -1, 1);  // 3 signs for 4 drives
  s.tau_min = 0.05;
  DriveAllocator alloc;
  EXPECT_THROW(alloc.configure(model, s, 0.01), std::invalid_argument);
}

TEST(Allocation, AllocateAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  const RobotModel model = load_shipped_robot("planar_4rrr_small");
  AllocationSettings s;
  s.antibacklash = true;
  s.signs = alternating_signs(4);
  s.tau_min = 0.05;
  DriveAllocator alloc;
  alloc.configure(model, s, 0.01);
  const Eigen::MatrixXd RtT = actuation_at(model, Eigen::Vector3d(0.01, 0.0, 0.0));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(4);
  const Eigen::Vector3d FM(0.2, -0.1, 0.01), big(500.0, 0.0, 0.0);
  AllocationResult r;
  alloc.allocate(RtT, FM, zero, r);
  test::MallocCounter counter;
  alloc.allocate(RtT, FM, zero, r);
  alloc.allocate(RtT, big, zero, r);  // the limit path (bisection) too
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace pgpc
