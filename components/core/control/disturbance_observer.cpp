#include "control/disturbance_observer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pgpc {

Eigen::Vector2d steady_state_gain(double Ts, double velocity_noise, double disturbance_noise) {
  if (!(Ts > 0.0 && velocity_noise > 0.0 && disturbance_noise > 0.0)) {
    throw std::invalid_argument("observer: velocity_noise and disturbance_noise must be > 0");
  }
  Eigen::Matrix2d F;
  F << 1.0, Ts, 0.0, 1.0;
  const Eigen::RowVector2d H(1.0, 0.0);
  const double R = velocity_noise * velocity_noise;
  Eigen::Matrix2d Q = Eigen::Matrix2d::Zero();
  Q(1, 1) = disturbance_noise * disturbance_noise;
  // The a posteriori covariance P, from the reading's own (a = its difference quotient), to the
  // fixed point of
  //   P- = F P F^T + Q,  K = P- H^T / (H P- H^T + R),  P = (I - K H) P- (I - K H)^T + K R K^T.
  Eigen::Matrix2d P = Eigen::Vector2d(R, 2.0 * R / (Ts * Ts)).asDiagonal();
  Eigen::Vector2d K = Eigen::Vector2d::Zero();
  for (int i = 0; i < 10000000; ++i) {
    const Eigen::Matrix2d prior = F * P * F.transpose() + Q;
    const Eigen::Vector2d next = prior * H.transpose() / (H * prior * H.transpose() + R);
    const Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity() - next * H;
    P = IKH * prior * IKH.transpose() + next * R * next.transpose();
    const double change = (next - K).cwiseAbs().maxCoeff();
    K = next;
    if (!K.allFinite()) break;
    if (i > 0 && change <= 1e-13 * K.cwiseAbs().maxCoeff()) return K;
  }
  throw std::invalid_argument(
      "observer: the Kalman gain did not settle for these velocity_noise and disturbance_noise");
}

void DisturbanceObserver::configure(int dof, const ObserverSettings& settings, double Ts) {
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
  if (settings.acceleration_trend && !(settings.trend_memory > 0.0 && Ts > 0.0)) {
    throw std::invalid_argument("observer.trend_memory: must be > 0");
  }
  if (settings.acceleration_trend && settings.kalman()) {
    throw std::invalid_argument("observer.acceleration_trend: not with the Kalman form");
  }
  if (settings.acceleration_trend && !(settings.trend_regularisation > 0.0)) {
    throw std::invalid_argument("observer.trend_regularisation: must be > 0");
  }
  if (settings.force_trend) {
    if (settings.acceleration_trend) {
      throw std::invalid_argument("observer.force_trend: not with acceleration_trend");
    }
    if (settings.kalman()) {
      throw std::invalid_argument("observer.force_trend: not with the Kalman form");
    }
    if (!(settings.trend_memory > 0.0 && Ts > 0.0)) {
      throw std::invalid_argument("observer.trend_memory: must be > 0");
    }
    if (!(settings.force_trend_regularisation > 0.0)) {
      throw std::invalid_argument("observer.force_trend_regularisation: must be > 0");
    }
  }
  if (!(settings.velocity_noise >= 0.0 && settings.disturbance_noise >= 0.0)) {
    throw std::invalid_argument("observer: the sensor and disturbance noises must be >= 0");
  }
  if (settings.kalman() && (settings.gain != 1.0 || settings.velocity_gain != 1.0)) {
    throw std::invalid_argument(
        "observer: gain and velocity_gain are not used with a declared sensor noise");
  }
  K_.setZero();
  if (settings.kalman()) {
    K_ = steady_state_gain(Ts, settings.velocity_noise, settings.disturbance_noise);
  }
  s_ = settings;
  n_ = dof;
  Ts_ = Ts;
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
  delta_a_.setZero(n_);
  d_used_.setZero(n_);
  acceleration_change_.setZero(n_);
  change_.setZero(n_);
  known_change_.setZero(n_);
  theta_.setZero(n_, n_);
  S_aa_.setZero(n_, n_);
  S_da_.setZero(n_, n_);
  regularised_.setZero(n_, n_);
  applied_force_.setZero(n_);
  force_change_.setZero(n_);
  S_ff_.setZero(n_);
  S_df_.setZero(n_);
  force_gain_.setZero(n_, n_);
  beta_ = std::exp(-Ts / settings.trend_memory);
  reset();
}

void DisturbanceObserver::reset() noexcept {
  have_model_ = false;
  d_.setZero();
  d_used_.setZero();
  acceleration_change_.setZero();
  known_change_.setZero();
  theta_.setZero();
  S_aa_.setZero();
  S_da_.setZero();
  innovation_.setZero();
  applied_force_.setZero();
  force_change_.setZero();
  S_ff_.setZero();
  S_df_.setZero();
  force_gain_.setZero();
  hold_ = false;
}

const PoseVector& DisturbanceObserver::extrapolate(
    const Eigen::Ref<const Eigen::VectorXd>& acceleration_change,
    const Eigen::Ref<const Eigen::VectorXd>& known_change) noexcept {
  d_used_ = d_;
  known_change_.setZero();
  if (s_.enabled && known_change.size() == n_ && known_change.allFinite()) {
    known_change_ = known_change;
    d_used_ += known_change_;
  }
  acceleration_change_.setZero();
  if (force_trend()) {
    d_used_.noalias() -= force_gain_ * applied_force_;  // the offset; apply_force() adds D F(k)
    return d_used_;
  }
  if (!s_.enabled || !s_.acceleration_trend || !acceleration_change.allFinite()) return d_used_;
  acceleration_change_ = acceleration_change;
  d_used_.noalias() += theta_ * acceleration_change_;
  return d_used_;
}

void DisturbanceObserver::apply_force(const Eigen::Ref<const Eigen::VectorXd>& force,
                                      bool hold) noexcept {
  if (!force_trend() || force.size() != n_ || !force.allFinite()) return;
  // d_p = d^ + known change + D (F(k) - F(k-1)), the force the law's prediction used
  force_change_ = force - applied_force_;
  applied_force_ = force;
  d_used_.noalias() += force_gain_ * applied_force_;
  hold_ = hold;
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

void DisturbanceObserver::remember(const DiscreteModel& model,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B_F,
                                   const Eigen::Ref<const Eigen::VectorXd>& X,
                                   const Eigen::Ref<const Eigen::VectorXd>& u,
                                   const Eigen::Ref<const Eigen::VectorXd>& known_step) noexcept {
  remember(model, B_F, X, u);
  c_ += known_step;  // e(k) then compares X^(k) with the prediction the law used
}

bool DisturbanceObserver::update(const Eigen::Ref<const Eigen::VectorXd>& X) noexcept {
  state_ = X;
  if (!s_.enabled || !have_model_) return true;
  // e = X^(k) - (A X^(k-1) + B u(k-1) + c + B_F d^)
  innovation_ = X;
  innovation_.noalias() -= A_ * X_prev_;
  innovation_.noalias() -= B_ * u_prev_;
  innovation_ -= c_;
  innovation_.noalias() -= B_F_ * d_used_;
  if (!innovation_.allFinite()) return false;
  if (s_.kalman()) return kalman_update();
  // x'^ = x'_pred + L (x'_meas - x'_pred): the velocity innovation, and the fit, take L of it.
  if (s_.velocity_gain < 1.0) {
    state_.tail(n_) -= (1.0 - s_.velocity_gain) * innovation_.tail(n_);
    innovation_.tail(n_) *= s_.velocity_gain;
  }
  // delta = argmin |V (B_F delta - e)|: a 2n x n least-squares problem (QR, full column rank:
  // the velocity block of B_F is Ts M_r^-1 to first order).
  weighted_ = innovation_;
  return correct_disturbance();
}

bool DisturbanceObserver::correct_disturbance() noexcept {
  // weighted_ holds the target of B_F delta (2n).
  fit_ = B_F_;
  fit_.bottomRows(n_) *= s_.velocity_weight;
  weighted_.tail(n_) *= s_.velocity_weight;
  qr_.compute(fit_);
  delta_.noalias() = qr_.solve(weighted_);
  if (!delta_.allFinite()) return false;
  // d^(k+1) = d_p(k) + gain delta: the force of the sample that ended.
  change_ = d_used_;
  change_ += s_.gain * delta_;
  if (s_.max_disturbance > 0.0) {
    change_ = change_.cwiseMax(-s_.max_disturbance).cwiseMin(s_.max_disturbance);
  }
  change_ -= d_;
  d_ += change_;
  d_used_ = d_;
  change_ -= known_change_;  // the trends fit what the controller does not model
  if (s_.acceleration_trend) fit_trend();
  if (s_.force_trend) fit_force_gain();
  return true;
}

void DisturbanceObserver::fit_force_gain() noexcept {
  // D_ii = S_df,i / (S_ff,i + eps) over the pairs (d^(k+1) - d^(k), F(k) - F(k-1)), bounded.
  if (hold_) return;
  S_ff_ *= beta_;
  S_ff_ += force_change_.cwiseAbs2();
  S_df_ *= beta_;
  S_df_ += change_.cwiseProduct(force_change_);
  for (int i = 0; i < n_; ++i) {
    const double gain = S_df_(i) / (S_ff_(i) + s_.force_trend_regularisation);
    force_gain_(i, i) = std::isfinite(gain) ? std::clamp(gain, -kMaxForceGain, kMaxForceGain) : 0.0;
  }
}

void DisturbanceObserver::fit_trend() noexcept {
  // Theta = S_da (S_aa + eps I)^-1 over the pairs (d^(k+1) - d^(k), a(k) - a(k-1)); eps keeps
  // a direction the plan never accelerates in at Theta = 0 there.
  S_aa_ *= beta_;
  S_aa_.noalias() += acceleration_change_ * acceleration_change_.transpose();
  S_da_ *= beta_;
  S_da_.noalias() += change_ * acceleration_change_.transpose();
  regularised_ = S_aa_;
  regularised_.diagonal().array() += s_.trend_regularisation;
  llt_.compute(regularised_);
  if (llt_.info() != Eigen::Success) return;
  // Theta^T = (S_aa + eps I)^-1 S_da^T (S_aa symmetric)
  theta_ = S_da_.transpose();
  llt_.solveInPlace(theta_);
  theta_.transposeInPlace();
  if (!theta_.allFinite()) theta_.setZero();
}

bool DisturbanceObserver::kalman_update() noexcept {
  // x'^ = x'_pred + K_v e_v with x'_pred = x'^(k) - e_v (state_ holds the measurement), per
  // DOF; the pose as measured.
  const auto e_v = innovation_.tail(n_);
  state_.tail(n_) += (K_(0) - 1.0) * e_v;
  delta_a_ = K_(1) * e_v;
  // The force of that acceleration over a sample: the fit of B_F delta to it (below).
  weighted_.head(n_) = 0.5 * Ts_ * Ts_ * delta_a_;
  weighted_.tail(n_) = Ts_ * delta_a_;
  return correct_disturbance();
}

}  // namespace pgpc
