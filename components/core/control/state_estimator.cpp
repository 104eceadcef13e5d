#include "control/state_estimator.hpp"

#include <cmath>

#include <Eigen/QR>

namespace pgpc {

const char* to_string(EstimateStatus status) {
  switch (status) {
    case EstimateStatus::kOk:
      return "ok";
    case EstimateStatus::kNotConverged:
      return "not_converged";
    case EstimateStatus::kInconsistent:
      return "inconsistent";
    case EstimateStatus::kSingular:
      return "singular";
  }
  return "unknown";
}

void StateEstimator::configure(const RobotModel& model, double residual_tolerance) {
  model_ = &model;
  tolerance_ = residual_tolerance;
  x_.setZero(model.dof());
  dx_.setZero(model.dof());
  s_.setZero(model.coordinate_count());
  R_.setZero(model.coordinate_count(), model.dof());
}

void StateEstimator::reset(const Eigen::Ref<const Eigen::VectorXd>& x0) {
  x_ = x0;
  dx_.setZero();
  residual_ = 0.0;
}

EstimateStatus StateEstimator::update(const Eigen::Ref<const Eigen::VectorXd>& q1,
                                      const Eigen::Ref<const Eigen::VectorXd>& dq1) noexcept {
  PoseVector x = x_;
  const double residual = model_->forward_kinematics(q1, x);
  if (!std::isfinite(residual)) return EstimateStatus::kNotConverged;
  residual_ = residual;
  if (residual > tolerance_) return EstimateStatus::kInconsistent;
  if (!model_->physical_coordinates(x, s_) || !model_->null_space_basis(s_, R_)) {
    return EstimateStatus::kSingular;
  }
  x_ = x;
  // (4): dq1 = R_q1 dx, over-determined for a redundant robot: least squares.
  const auto Rq1 = R_.middleRows(model_->dof(), model_->arm_count());
  Eigen::HouseholderQR<DriveJacobian> qr(Rq1);
  const DriveVector rhs = dq1;  // fixed capacity: solve() copies its right side by type
  dx_.noalias() = qr.solve(rhs);
  return EstimateStatus::kOk;
}

}  // namespace pgpc
