#pragma once
// The run's supervision after each control step, one rule for gpc_offline and gpc_controller:
// the following-error window (control/following_error.hpp) and the frozen-encoder check
// (control/frozen_encoder.hpp). A fault replaces the controller's status with
// kFollowingError or kEncoderFrozen and its output with zero, for this and every later sample
// (latched): the allocator then commands zero torque ("skipped"), which starts the plant's or
// the bridge's safe state (zero torque, quick stop).
//
// Ports: in sample k, the drive angles q1, the controller's output and prediction, w(k); out the
// status the sample ends with. check() is noexcept and allocates nothing.

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "control/following_error.hpp"
#include "control/frozen_encoder.hpp"
#include "control/path_controller.hpp"

namespace pgpc {

class LoopSupervision {
 public:
  void configure(const RobotModel& model, const SupervisionConfig& supervision, double Ts);

  /// After controller.step() of sample k gave `out` (status `status`) from the angles q1, with
  /// w(k) the reference: the status the sample ends with; on a fault out.u is zeroed.
  ControllerStatus check(std::uint64_t k, const Eigen::Ref<const Eigen::VectorXd>& q1,
                         const PathController& controller,
                         const Eigen::Ref<const Eigen::VectorXd>& reference,
                         ControllerStatus status, ControllerOutput& out) noexcept;

  bool faulted() const { return status_ != ControllerStatus::kOk; }
  /// True once, at the sample that faulted (for the one FAULT message).
  bool faulted_now() const { return faulted_now_; }
  /// The fault in words (allocates; call when faulted_now()).
  std::string describe() const;
  const FollowingErrorMonitor& following_error() const { return following_error_; }
  const FrozenEncoderMonitor& frozen_encoder() const { return frozen_encoder_; }

 private:
  FollowingErrorMonitor following_error_;
  FrozenEncoderMonitor frozen_encoder_;
  DriveVector predicted_;
  ControllerStatus status_ = ControllerStatus::kOk;  // kOk, or the fault it latched
  bool faulted_now_ = false;
};

}  // namespace pgpc
