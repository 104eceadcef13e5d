#include "control/disturbance_observer.hpp"

#include <algorithm>
#include <stdexcept>

namespace pgpc {

void DisturbanceObserver::configure(int dof, const ObserverSettings& settings) {
  if (dof < 1 || dof > kMaxDof) throw std::invalid_argument("observer: dof must be 1..3");
  if (!(settings.gain > 0.0 && settings.gain <= 1.0)) {
    throw std::invalid_argument("observer.gain: must be in (0, 1]");
  }
  if (!(settings.velocity_weight >= 0.0)) {
    throw std::invalid_argument("observer.velocity_weight: must be >= 0");
  }
  if (!(settings.max_disturbance >= 0.0)) {
    throw std::invalid_argument("observer.max_disturbance: must be >= 0");
  }
  if (!(settings.velocity_gain > 0.0 && settings.velocity_gain <= 1.0)) {
    throw std::invalid_argument("observer.velocity_gain: must be in (0, 1]");
  }
  s_ = settings;
  n_ = dof;
  A_.setZero(2 * n_, 2 * n_);
  B_.setZero(2 * n_, 0);
  c_.setZero(2 * n_);
  X_prev_.setZero(2 * n_);
  innovation_.setZero(2 * n_);
  weighted_.setZero(2 * n_);
  state_.setZero(2 * n_);
  u_prev_.setZero(0);
  B_F_.setZero(2 * n_, n_);
  fit_.setZero(2 * n_, n_);
  qr_ = decltype(qr_)(2 * n_, n_);
  d_.setZero(n_);
  delta_.setZero(n_);
  reset();
}

void DisturbanceObserver::reset() noexcept {
  have_model_ = false;
  d_.setZero();
  innovation_.setZero();
}

void DisturbanceObserver::remember(const DiscreteModel& model,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B_F,
                                   const Eigen::Ref<const Eigen::VectorXd>& X,
                                   const Eigen::Ref<const Eigen::VectorXd>& u) noexcept {
  A_ = model.A;
  B_ = model.B;
  c_ = model.d;
  B_F_ = B_F;
  X_prev_ = X;
  u_prev_ = u;
  have_model_ = true;
}

bool DisturbanceObserver::update(const Eigen::Ref<const Eigen::VectorXd>& X) noexcept {
  state_ = X;
  if (!s_.enabled || !have_model_) return true;
  // e = X^(k) - (A X^(k-1) + B u(k-1) + c + B_F d^)
  innovation_ = X;
  innovation_.noalias() -= A_ * X_prev_;
  innovation_.noalias() -= B_ * u_prev_;
  innovation_ -= c_;
  innovation_.noalias() -= B_F_ * d_;
  if (!innovation_.allFinite()) return false;
  // x'^ = x'_pred + L (x'_meas - x'_pred): the velocity innovation, and the fit, take L of it.
  if (s_.velocity_gain < 1.0) {
    state_.tail(n_) -= (1.0 - s_.velocity_gain) * innovation_.tail(n_);
    innovation_.tail(n_) *= s_.velocity_gain;
  }
  // delta = argmin |V (B_F delta - e)|: a 2n x n least-squares problem (QR, full column rank:
  // the velocity block of B_F is Ts M_r^-1 to first order).
  fit_ = B_F_;
  fit_.bottomRows(n_) *= s_.velocity_weight;
  weighted_ = innovation_;
  weighted_.tail(n_) *= s_.velocity_weight;
  qr_.compute(fit_);
  delta_.noalias() = qr_.solve(weighted_);
  if (!delta_.allFinite()) return false;
  d_ += s_.gain * delta_;
  if (s_.max_disturbance > 0.0) {
    d_ = d_.cwiseMax(-s_.max_disturbance).cwiseMin(s_.max_disturbance);
  }
  return true;
}

}  // namespace pgpc
