#pragma once
// Frozen-encoder supervision: a drive whose angle reads exactly the same, sample after sample,
// while the model says it moved, has an encoder that stopped counting (or a drive that is
// stuck): its angle no longer tells where the robot is. For drive i, over the samples since its
// reading last changed,
//   held_i = number of samples with q1_i(k) == q1_i(k-1) (bit for bit),
//   moved_i = sum of |dq1_i predicted| over them (the controller's one-step prediction of (6)
//             mapped to the drive by (4): R_q1 (x^(k+1) - x^(k))),
// and held_i Ts >= time with moved_i > counts * step_i faults the run (latched), step_i =
// 2 pi / (encoder_counts_i gear_ratio_i) the drive's joint-side encoder step (robot file;
// 1e-5 rad where encoder_counts is 0, not known). At rest, or under a pure null-space preload,
// the prediction is still, so nothing faults; a live encoder's noise and quantisation change the
// reading as soon as the drive moves by a step.
//
// Ports: in q1 (m) [rad], the predicted drive step (m) [rad]; out the verdict, the drive.
// configure() may throw; check() is noexcept and allocates nothing.

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "config/deploy_config.hpp"
#include "robot/robot_model.hpp"

namespace pgpc {

class FrozenEncoderMonitor {
 public:
  void configure(const RobotModel& model, const SupervisionConfig& supervision, double Ts);
  void reset() noexcept;

  /// Sample k: the measured angles and the controller's predicted step of each drive.
  /// True when the run is (or already was) faulted.
  bool check(std::uint64_t k, const Eigen::Ref<const Eigen::VectorXd>& q1,
             const Eigen::Ref<const Eigen::VectorXd>& predicted_step) noexcept;

  bool enabled() const { return enabled_; }
  bool faulted() const { return faulted_; }
  int fault_drive() const { return fault_drive_; }
  /// "frozen encoder: drive 1 (0-based) read 0.5236 rad unchanged for 0.050 s at sample 212
  /// while the model predicted 3.1e-03 rad of motion (20 steps of 2.4e-06 rad)".
  std::string describe() const;

 private:
  bool enabled_ = true;
  int m_ = 0;
  double Ts_ = 0.0, counts_ = 0.0;
  std::uint64_t samples_needed_ = 1;
  DriveVector step_, last_q1_, moved_;
  Eigen::Matrix<std::uint64_t, Eigen::Dynamic, 1, 0, kMaxArms, 1> held_;
  bool have_last_ = false;
  bool faulted_ = false;
  int fault_drive_ = -1;
  std::uint64_t fault_sample_ = 0;
  double fault_angle_ = 0.0, fault_moved_ = 0.0;
};

}  // namespace pgpc
