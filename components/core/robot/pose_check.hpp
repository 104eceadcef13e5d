#pragma once
// Is a platform pose usable on a robot? The one check behind the trajectory validation (every
// sample and the points between) and the robot file's `home`:
//   1. reachable: every arm reaches its attachment point, |l1 - l2| < |p_WC - p_WA| < l1 + l2,
//      and the inverse kinematics has a solution on the configured elbow branches;
//   2. leg margin: min_i |sin(q2_i - q1_i)| >= leg_singularity_margin (no leg stretched/folded);
//   3. actuation margin: the inverse condition number of R_q1 >= actuation_singularity_margin
//      (the drives keep control of every direction of the platform).
// Messages print a measure and its bound with enough digits that they differ
// ("0.14998 < margin 0.15", never "0.150 < 0.150").

#include <string>

#include <Eigen/Core>

#include "robot/robot_model.hpp"

namespace pgpc {

struct PoseCheck {
  bool ok = true;
  std::string reason;      ///< empty when ok, else the first failed check, in words
  double leg = 1.0;        ///< min_i |sin(q2_i - q1_i)| (1 when unreachable)
  int leg_arm = 0;         ///< the arm of that minimum, as arms[i] in the robot file
  double actuation = 1.0;  ///< inverse condition number of R_q1 diag(L, L, 1)
};

/// Checks x (dof entries) in the order above; the measures are filled as far as they were
/// computed. Allocates only to write a failure's reason.
PoseCheck check_pose(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& x);

/// "a < margin b" (or "a > limit b", with `relation`), both printed with the fewest significant
/// digits (at least 3) at which they read differently.
std::string compare_text(double value, const char* relation, const char* bound_name, double bound);

}  // namespace pgpc
