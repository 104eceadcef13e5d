#include "control/allocation_stage.hpp"

namespace pgpc {

void AllocationStage::configure(const RobotModel& model, const AllocationSettings& settings,
                                Design design, double Ts) {
  model_ = &model;
  design_ = design;
  allocator_.configure(model, settings, Ts);
  s_.setZero(model.coordinate_count());
  R_.setZero(model.coordinate_count(), model.dof());
  RtT_.setZero(model.dof(), model.arm_count());
  previous_.setZero(model.arm_count());
}

AllocationStatus AllocationStage::step(const Eigen::Ref<const Eigen::VectorXd>& pose_estimate,
                                       const Eigen::Ref<const Eigen::VectorXd>& controller_input,
                                       StageResult& out) noexcept {
  const int n = model_->dof(), m = model_->arm_count();
  out.FM.setZero(n);
  out.allocation.torque.setZero(m);
  if (pose_estimate.size() != n || controller_input.size() != input_size() ||
      !pose_estimate.allFinite() || !controller_input.allFinite()) {
    return out.allocation.status = AllocationStatus::kNonFinite;
  }
  if (!model_->physical_coordinates(pose_estimate, s_) || !model_->null_space_basis(s_, R_)) {
    return out.allocation.status = AllocationStatus::kSingular;
  }
  RtT_ = R_.middleRows(n, m).transpose();
  DriveVector preference(m);
  if (design_ == Design::kTwoStep) {
    out.FM = controller_input;
    // Zero (the minimum-norm preload), or the last torques relaxing toward it.
    preference = allocator_.preference_factor() * previous_;
  } else {
    out.FM.noalias() = RtT_ * controller_input;
    preference = controller_input;
  }
  const AllocationStatus status = allocator_.allocate(RtT_, out.FM, preference, out.allocation);
  previous_ = out.allocation.torque;
  return status;
}

AllocationStatus AllocationStage::step(ControllerStatus controller,
                                       const Eigen::Ref<const Eigen::VectorXd>& pose_estimate,
                                       const Eigen::Ref<const Eigen::VectorXd>& controller_input,
                                       StageResult& out) noexcept {
  if (usable(controller)) return step(pose_estimate, controller_input, out);
  out.FM.setZero(model_->dof());
  out.allocation.torque.setZero(model_->arm_count());
  out.allocation.lost_sign = 0;
  return out.allocation.status = AllocationStatus::kSkipped;
}

}  // namespace pgpc
