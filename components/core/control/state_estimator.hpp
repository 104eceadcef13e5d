#pragma once
// State estimation from drive measurements only, as on real hardware:
//   pose x  by forward kinematics over the (redundant) set of drive angles q1 (least squares,
//           Gauss-Newton from the last estimate);
//   x'      by least squares through (4): q1' = R_q1 x'.

#include <Eigen/Core>

#include "robot/robot_model.hpp"

namespace pgpc {

enum class EstimateStatus {
  kOk,
  kNotConverged,  ///< Gauss-Newton did not converge
  kInconsistent,  ///< the drives disagree: residual above tolerance (a slipped encoder?)
  kSingular,      ///< the estimate is at a singular pose
};

const char* to_string(EstimateStatus status);

class StateEstimator {
 public:
  /// residual_tolerance: largest acceptable leg-length mismatch of the fit [m].
  void configure(const RobotModel& model, double residual_tolerance = 1e-3);
  /// Starts from a known pose (the home pose, or the first trajectory point).
  void reset(const Eigen::Ref<const Eigen::VectorXd>& x0);
  /// New measurement; no heap allocation. On failure the previous estimate is kept.
  EstimateStatus update(const Eigen::Ref<const Eigen::VectorXd>& q1,
                        const Eigen::Ref<const Eigen::VectorXd>& dq1) noexcept;

  const PoseVector& pose() const { return x_; }
  const PoseVector& velocity() const { return dx_; }
  double residual() const { return residual_; }

 private:
  const RobotModel* model_ = nullptr;
  double tolerance_ = 1e-3;
  PoseVector x_;
  PoseVector dx_;
  double residual_ = 0.0;
  CoordinateVector s_;
  NullSpaceBasis R_;
};

}  // namespace pgpc
