// AllocationStage's skipped rule: without usable control the stage commands zero torque and
// says kSkipped ("skipped" in log.csv, kAllocationSkipped on the wire), allocating nothing.

#include <cstddef>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "control/allocation_stage.hpp"
#include "malloc_counter.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

TEST(AllocationStage, WithoutUsableControlItSkipsToZeroTorqueAndAllocatesNothing) {
  const RobotModel model = test::load_shipped_robot(test::shipped_robot_names().front());
  AllocationStage stage;
  stage.configure(model, AllocationSettings{}, Design::kTwoStep, 0.01);
  const Eigen::VectorXd pose = test::test_pose(model, 0.01, -0.01, 0.05);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(model.dof(), 0.3);
  StageResult out;
  ASSERT_EQ(stage.step(ControllerStatus::kOk, pose, u, out), AllocationStatus::kOk);
  ASSERT_GT(out.allocation.torque.norm(), 0.0);

  AllocationStatus status = AllocationStatus::kOk;
  std::size_t allocations = 0;
  {
    const test::MallocCounter counter;
    status = stage.step(ControllerStatus::kFollowingError, pose, u, out);
    allocations = counter.count();
  }
  EXPECT_EQ(status, AllocationStatus::kSkipped);
  if (test::malloc_counting_available()) {
    EXPECT_EQ(allocations, 0u);
  }
  EXPECT_EQ(out.allocation.status, AllocationStatus::kSkipped);
  EXPECT_EQ(out.allocation.torque, Eigen::VectorXd::Zero(model.arm_count()));
  EXPECT_EQ(out.FM, Eigen::VectorXd::Zero(model.dof()));
  EXPECT_EQ(out.allocation.lost_sign, 0u);
  EXPECT_STREQ(to_string(AllocationStatus::kSkipped), "skipped");
}

TEST(AllocationStage, UsableControlIsAllocatedAsStepDoes) {
  const RobotModel model = test::load_shipped_robot(test::shipped_robot_names().front());
  AllocationStage a, b;
  a.configure(model, AllocationSettings{}, Design::kTwoStep, 0.01);
  b.configure(model, AllocationSettings{}, Design::kTwoStep, 0.01);
  const Eigen::VectorXd pose = test::test_pose(model, 0.0, 0.01, -0.02);
  const Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(model.dof(), -0.2, 0.4);
  StageResult ra, rb;
  EXPECT_EQ(a.step(ControllerStatus::kPseudoInverse, pose, u, ra), b.step(pose, u, rb));
  EXPECT_EQ(ra.allocation.torque, rb.allocation.torque);
  EXPECT_EQ(ra.FM, rb.FM);
}

}  // namespace
}  // namespace pgpc
