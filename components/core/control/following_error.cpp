#include "control/following_error.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pgpc {

void FollowingErrorMonitor::configure(const SupervisionConfig& s, double Ts) {
  if (!(Ts > 0.0)) throw std::invalid_argument("following error: Ts must be > 0");
  if (!(s.position_window > 0.0) || !(s.orientation_window > 0.0) ||
      !(s.following_error_time >= 0.0)) {
    throw std::invalid_argument("following error: windows must be > 0 and the time >= 0");
  }
  enabled_ = s.following_error;
  position_window_ = s.position_window;
  orientation_window_ = s.orientation_window;
  time_ = s.following_error_time;
  Ts_ = Ts;
  // count Ts >= time, with a relative slack so that time = 5 Ts needs 5 samples, not 6.
  samples_needed_ = static_cast<std::uint64_t>(std::max(1.0, std::ceil(time_ / Ts - 1e-9)));
  reset();
}

void FollowingErrorMonitor::reset() noexcept {
  outside_ = 0;
  faulted_ = false;
  fault_sample_ = 0;
  fault_position_ = fault_orientation_ = 0.0;
  max_position_ = max_orientation_ = 0.0;
}

FollowingErrorStatus FollowingErrorMonitor::check(
    std::uint64_t k, const Eigen::Ref<const Eigen::VectorXd>& estimate,
    const Eigen::Ref<const Eigen::VectorXd>& reference) noexcept {
  if (faulted_) return FollowingErrorStatus::kFault;
  if (estimate.size() < 2 || estimate.size() != reference.size()) {
    return FollowingErrorStatus::kInside;  // the controller's own size checks report this
  }
  const double position = (estimate.head<2>() - reference.head<2>()).norm();
  const double orientation = estimate.size() == 3 ? std::abs(estimate(2) - reference(2)) : 0.0;
  max_position_ = std::max(max_position_, position);
  max_orientation_ = std::max(max_orientation_, orientation);
  if (!enabled_) return FollowingErrorStatus::kInside;
  // A non-finite error is outside the window (NaN compares false).
  const bool inside = position <= position_window_ && orientation <= orientation_window_;
  if (inside) {
    outside_ = 0;
    return FollowingErrorStatus::kInside;
  }
  if (++outside_ < samples_needed_) return FollowingErrorStatus::kOutside;
  faulted_ = true;
  fault_sample_ = k;
  fault_position_ = position;
  fault_orientation_ = orientation;
  return FollowingErrorStatus::kFault;
}

std::string FollowingErrorMonitor::describe() const {
  char text[256];
  const bool position = !(fault_position_ <= position_window_);
  std::snprintf(text, sizeof text,
                "following error at sample %llu (t = %.3f s): %s error %.4g %s > window %.4g %s "
                "for %.3f s: the path is lost",
                static_cast<unsigned long long>(fault_sample_),
                static_cast<double>(fault_sample_) * Ts_, position ? "position" : "orientation",
                position ? fault_position_ * 1e3 : fault_orientation_ * 1e3,
                position ? "mm" : "mrad",
                position ? position_window_ * 1e3 : orientation_window_ * 1e3,
                position ? "mm" : "mrad", static_cast<double>(samples_needed_) * Ts_);
  return text;
}

}  // namespace pgpc
