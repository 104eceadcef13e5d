#pragma once
// The drive-allocator component's sample: the controller's output in, drive torques out.
// It recomputes R^T T at the controller's pose estimate itself (it does not trust a matrix
// sent over the wire), so the offline loop and the DDS process run exactly this code.
//
//   two-step design: FM = u (the controller's generalized forces), u_drive by (17)
//   direct design:   u is already drive torques; FM = R^T T u, and the allocator keeps u
//                    (preference u_pref = u) except where antibacklash or limits move it
//                    along the null space.
// Ports: in  pose estimate x^ (n), controller input u (n or m);  out drive torques (m).

#include <Eigen/Core>

#include "control/drive_allocation.hpp"
#include "control/linear_model.hpp"
#include "control/path_controller.hpp"

namespace pgpc {

struct StageResult {
  AllocationResult allocation;
  PoseVector FM;  ///< the generalized force the torques realise (before alpha scaling)
};

class AllocationStage {
 public:
  /// Ts: the sample period [s] (the allocator's preload relaxation).
  void configure(const RobotModel& model, const AllocationSettings& settings, Design design,
                 double Ts);
  AllocationStatus step(const Eigen::Ref<const Eigen::VectorXd>& pose_estimate,
                        const Eigen::Ref<const Eigen::VectorXd>& controller_input,
                        StageResult& out) noexcept;
  /// One sample as the offline loop and drive_allocator run it: step() when the controller's
  /// status is usable; otherwise the skipped rule: zero torque and zero FM, status kSkipped
  /// (the inputs are not read, the allocator's memory is kept), which starts the clock owner's
  /// safe state (SampleClockLoop).
  AllocationStatus step(ControllerStatus controller,
                        const Eigen::Ref<const Eigen::VectorXd>& pose_estimate,
                        const Eigen::Ref<const Eigen::VectorXd>& controller_input,
                        StageResult& out) noexcept;
  Design design() const { return design_; }
  int input_size() const {
    return design_ == Design::kTwoStep ? model_->dof() : model_->arm_count();
  }
  const DriveAllocator& allocator() const { return allocator_; }

 private:
  const RobotModel* model_ = nullptr;
  Design design_ = Design::kTwoStep;
  DriveAllocator allocator_;
  CoordinateVector s_;
  NullSpaceBasis R_;
  ActuationMatrix RtT_;
  DriveVector previous_;
};

}  // namespace pgpc
