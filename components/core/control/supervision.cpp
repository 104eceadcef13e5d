#include "control/supervision.hpp"

namespace pgpc {

void LoopSupervision::configure(const RobotModel& model, const SupervisionConfig& s, double Ts) {
  following_error_.configure(s, Ts);
  frozen_encoder_.configure(model, s, Ts);
  predicted_.setZero(model.arm_count());
  status_ = ControllerStatus::kOk;
  faulted_now_ = false;
}

ControllerStatus LoopSupervision::check(std::uint64_t k,
                                        const Eigen::Ref<const Eigen::VectorXd>& q1,
                                        const PathController& controller,
                                        const Eigen::Ref<const Eigen::VectorXd>& reference,
                                        ControllerStatus status, ControllerOutput& out) noexcept {
  faulted_now_ = false;
  if (status_ == ControllerStatus::kOk) {
    // The readings of sample k against the motion predicted at k-1, whatever this sample's
    // estimate made of them: a frozen drive makes the estimate inconsistent too, and the
    // drive is the better name for the fault.
    if (frozen_encoder_.check(k, q1, predicted_)) {
      status_ = ControllerStatus::kEncoderFrozen;
      faulted_now_ = true;
    } else if (usable(status) &&
               following_error_.check(k, out.pose, reference) == FollowingErrorStatus::kFault) {
      status_ = ControllerStatus::kFollowingError;
      faulted_now_ = true;
    }
    if (usable(status)) {
      controller.predicted_drive_step(predicted_);
    } else {
      predicted_.setZero();  // no prediction without an estimate
    }
  }
  if (status_ == ControllerStatus::kOk) return status;
  out.u.setZero();
  return out.status = status_;
}

std::string LoopSupervision::describe() const {
  if (status_ == ControllerStatus::kFollowingError) return following_error_.describe();
  if (status_ == ControllerStatus::kEncoderFrozen) return frozen_encoder_.describe();
  return "";
}

}  // namespace pgpc
