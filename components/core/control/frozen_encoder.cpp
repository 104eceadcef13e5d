#include "control/frozen_encoder.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pgpc {
namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kUnknownStep = 1e-5;  // [rad] where the robot file gives no encoder counts
}  // namespace

void FrozenEncoderMonitor::configure(const RobotModel& model, const SupervisionConfig& s,
                                     double Ts) {
  if (!(Ts > 0.0)) throw std::invalid_argument("frozen encoder: Ts must be > 0");
  enabled_ = s.frozen_encoder;
  m_ = model.arm_count();
  Ts_ = Ts;
  counts_ = s.frozen_encoder_counts;
  samples_needed_ =
      static_cast<std::uint64_t>(std::max(1.0, std::ceil(s.frozen_encoder_time / Ts - 1e-9)));
  step_.resize(m_);
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& arm = model.description().arms[static_cast<std::size_t>(i)];
    step_(i) =
        arm.encoder_counts > 0 ? kTwoPi / (arm.encoder_counts * arm.gear_ratio) : kUnknownStep;
  }
  last_q1_.setZero(m_);
  moved_.setZero(m_);
  held_.setZero(m_);
  reset();
}

void FrozenEncoderMonitor::reset() noexcept {
  have_last_ = faulted_ = false;
  fault_drive_ = -1;
  moved_.setZero();
  held_.setZero();
}

bool FrozenEncoderMonitor::check(std::uint64_t k, const Eigen::Ref<const Eigen::VectorXd>& q1,
                                 const Eigen::Ref<const Eigen::VectorXd>& predicted_step) noexcept {
  if (faulted_) return true;
  if (!enabled_ || q1.size() != m_ || predicted_step.size() != m_) return false;
  for (int i = 0; i < m_; ++i) {
    if (have_last_ && q1(i) == last_q1_(i)) {
      ++held_(i);
      if (std::isfinite(predicted_step(i))) moved_(i) += std::abs(predicted_step(i));
    } else {
      held_(i) = 0;
      moved_(i) = 0.0;
    }
    last_q1_(i) = q1(i);
    if (held_(i) >= samples_needed_ && moved_(i) > counts_ * step_(i)) {
      faulted_ = true;
      fault_drive_ = i;
      fault_sample_ = k;
      fault_angle_ = q1(i);
      fault_moved_ = moved_(i);
      return true;
    }
  }
  have_last_ = true;
  return false;
}

std::string FrozenEncoderMonitor::describe() const {
  char text[256];
  std::snprintf(text, sizeof text,
                "frozen encoder: drive %d (0-based) read %.6g rad unchanged for %.3f s at sample "
                "%llu while the model predicted %.3g rad of motion (%g steps of %.3g rad)",
                fault_drive_, fault_angle_, static_cast<double>(samples_needed_) * Ts_,
                static_cast<unsigned long long>(fault_sample_), fault_moved_, counts_,
                fault_drive_ >= 0 ? step_(fault_drive_) : 0.0);
  return text;
}

}  // namespace pgpc
