#include "control/path_controller.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace pgpc {

const char* to_string(ControllerStatus status) {
  switch (status) {
    case ControllerStatus::kOk:
      return "ok";
    case ControllerStatus::kPseudoInverse:
      return "pseudo_inverse";
    case ControllerStatus::kEstimateFailed:
      return "estimate_failed";
    case ControllerStatus::kLinearizeFailed:
      return "linearize_failed";
    case ControllerStatus::kSolverFailed:
      return "solver_failed";
    case ControllerStatus::kBadInput:
      return "bad_input";
    case ControllerStatus::kFollowingError:
      return "following_error";
    case ControllerStatus::kEncoderFrozen:
      return "encoder_frozen";
  }
  return "unknown";
}

void PathController::configure(const RobotModel& model, const ControllerSettings& settings,
                               double Ts) {
  model_ = &model;
  settings_ = settings;
  if (settings_.observer.acceleration_trend && settings_.criterion != Criterion::kTracking) {
    throw std::invalid_argument(
        "observer.acceleration_trend: needs the planned velocities (criterion: tracking)");
  }
  if (settings_.criterion == Criterion::kTracking) {
    if (!(settings_.velocity_samples > 0.0)) {
      throw std::invalid_argument("velocity_samples must be > 0");
    }
    const double scale = settings_.velocity_samples * Ts;
    settings_.law.velocity_weight = scale * scale;
  } else {
    settings_.law.velocity_weight = 0.0;
  }
  estimator_.configure(model, settings.estimate_tolerance);
  linearizer_.configure(model, settings.design, Ts, settings.fd_step);
  const int n = model.dof(), nu = linearizer_.input_size();
  law_.configure(settings_.law, n, nu);
  // The structured square-root law reads only the model form; the condensed G (O(N^2) to fill)
  // is formed for the dense laws, and for the structured law's rank-deficient fallback, which
  // only lambda = mu = 0 can reach.
  const bool condensed = settings_.law.solver != Solver::kSquareRoot ||
                         (settings_.law.lambda == 0.0 && settings_.law.smoothing == 0.0);
  resize_prediction(prediction_, settings.law.horizon, n, nu, settings_.law.velocity_weight > 0.0,
                    condensed);
  if (!(settings_.viscous_friction >= 0.0) || !(settings_.coulomb_friction >= 0.0) ||
      (settings_.coulomb_friction > 0.0 && !(settings_.coulomb_velocity > 0.0))) {
    throw std::invalid_argument(
        "drive_model: friction must be >= 0, coulomb_velocity > 0 with coulomb_friction");
  }
  if (settings_.models_friction() &&
      !(settings_.observer.enabled && settings_.criterion == Criterion::kTracking)) {
    throw std::invalid_argument("drive_model: friction needs the observer and criterion: tracking");
  }
  if (!(settings_.gear_stiffness >= 0.0) || !std::isfinite(settings_.gear_stiffness)) {
    throw std::invalid_argument("drive_model.gear_stiffness: must be finite and >= 0");
  }
  observer_.configure(n, settings.observer, Ts);
  if ((settings_.observer.enabled || settings_.gear_stiffness > 0.0) &&
      settings_.design == Design::kTwoStep) {
    saturation_.configure(model, AllocationSettings{}, Ts);
  }
  no_preference_.setZero(model.arm_count());
  saturated_.torque.setZero(model.arm_count());
  u_produced_.setZero(nu);
  twist_.setZero(model.arm_count());
  q1_joint_.setZero(model.arm_count());
  B_F_.setZero(2 * n, n);
  pinv_RtT_.setZero(nu, n);
  X_.setZero(2 * n);
  u_prev_.setZero(nu);
  u_before_.setZero(nu);
  u_all_.setZero(settings.law.horizon * nu);
  Ts_ = Ts;
  planned_velocity_.setZero(n);
  planned_acceleration_.setZero(n);
  acceleration_change_.setZero(n);
  friction_force_.setZero(n);
  friction_change_.setZero(n);
  previous_plan_velocity_.setZero(n);
  drive_velocity_.setZero(model.arm_count());
  drive_velocity_next_.setZero(model.arm_count());
}

void PathController::reset(const Eigen::Ref<const Eigen::VectorXd>& x0) {
  estimator_.reset(x0);
  observer_.reset();
  u_prev_.setZero();
  twist_.setZero();
  // The robot rests before the start: the plan's velocity and acceleration were zero.
  planned_velocity_.setZero();
  planned_acceleration_.setZero();
  acceleration_change_.setZero();
  friction_force_.setZero();
  friction_change_.setZero();
  previous_plan_velocity_.setZero();
}

void PathController::planned_acceleration_change(
    const Eigen::Ref<const Eigen::VectorXd>& wv) noexcept {
  // a(k) = (v_ref(k+1) - v_ref(k)) / Ts, v_ref(k+1) the first planned velocity of wv and
  // v_ref(k) that of the step before; the observer's trend takes a(k) - a(k-1).
  if (!settings_.observer.acceleration_trend || settings_.law.velocity_weight == 0.0) return;
  const int n = model_->dof();
  const PoseVector acceleration = (wv.head(n) - planned_velocity_) / Ts_;  // a(k)
  acceleration_change_ = acceleration - planned_acceleration_;
  planned_acceleration_ = acceleration;
  planned_velocity_ = wv.head(n);
}

ControllerStatus PathController::step(const Eigen::Ref<const Eigen::VectorXd>& q1,
                                      const Eigen::Ref<const Eigen::VectorXd>& dq1,
                                      const Eigen::Ref<const Eigen::VectorXd>& w,
                                      const Eigen::Ref<const Eigen::VectorXd>& wv,
                                      ControllerOutput& out) noexcept {
  const int n = model_->dof(), nu = linearizer_.input_size();
  out.u.setZero(nu);
  out.disturbance.setZero(n);
  const bool velocities = settings_.law.velocity_weight > 0.0;
  if (q1.size() != model_->arm_count() || dq1.size() != model_->arm_count() ||
      w.size() != settings_.law.horizon * n || !q1.allFinite() || !dq1.allFinite() ||
      !w.allFinite() || (velocities && (wv.size() != w.size() || !wv.allFinite()))) {
    observer_.forget();
    return out.status = ControllerStatus::kBadInput;
  }
  planned_acceleration_change(wv);
  // The joint side of the gears: the encoders' reading less the twist of the held torque.
  q1_joint_ = q1;
  if (settings_.gear_stiffness > 0.0) q1_joint_ -= twist_;
  if (estimator_.update(q1_joint_, dq1) != EstimateStatus::kOk) {
    observer_.forget();
    return out.status = ControllerStatus::kEstimateFailed;
  }
  out.pose = estimator_.pose();
  out.velocity = estimator_.velocity();
  X_.head(n) = out.pose;
  X_.tail(n) = out.velocity;
  // The innovation of the sample that ended corrects d^ (X^(k) against the last prediction)
  // and filters the velocity estimate (observer.velocity_gain).
  if (observer_.enabled()) {
    observer_.update(X_);
    X_ = observer_.state();
    out.velocity = X_.tail(n);
  }
  if (linearizer_.linearize(X_, u_prev_, discrete_) != LinearizeStatus::kOk) {
    observer_.forget();
    return out.status = ControllerStatus::kLinearizeFailed;
  }
  predicted_ = discrete_;
  if (observer_.enabled()) {
    disturbance_input_matrix();
    if (settings_.models_friction()) {
      friction_change(wv);
      out.disturbance = observer_.extrapolate(acceleration_change_, friction_change_);
    } else {
      out.disturbance = observer_.extrapolate(acceleration_change_);
    }
    predicted_.d.noalias() += B_F_ * out.disturbance;
  }
  predict(predicted_, X_, settings_.law.horizon, n, prediction_);
  u_before_ = u_prev_;
  const LawStatus law = law_.solve(prediction_, w, wv, u_prev_, u_all_, out.sqrt_J);
  if (law == LawStatus::kFailed || !u_all_.allFinite()) {
    observer_.forget();
    return out.status = ControllerStatus::kSolverFailed;
  }
  out.u = u_all_.head(nu);
  u_prev_ = out.u;
  if (observer_.enabled() || settings_.gear_stiffness > 0.0) produced_input(out.u);
  if (observer_.enabled()) observer_.remember(discrete_, B_F_, X_, u_produced_);
  if (settings_.gear_stiffness > 0.0) {
    // tau(k) / k for the next reading: the drive torques of the input just computed.
    if (linearizer_.design() == Design::kTwoStep) {
      twist_ = saturated_.torque;
    } else {
      twist_ = u_produced_;
    }
    // The gear carries the drive torque less the motor's friction (drive_velocity_ holds the
    // sample's mean tau_f after friction_change()).
    if (settings_.models_friction()) twist_ -= drive_velocity_;
    twist_ /= settings_.gear_stiffness;
  }
  return out.status = law == LawStatus::kPseudoInverse ? ControllerStatus::kPseudoInverse
                                                       : ControllerStatus::kOk;
}

namespace {

/// ln cosh(x), without overflow: |x| + ln(1 + e^(-2|x|)) - ln 2.
double log_cosh(double x) noexcept {
  const double a = std::abs(x);
  return a + std::log1p(std::exp(-2.0 * a)) - std::log(2.0);
}

}  // namespace

void PathController::friction_change(const Eigen::Ref<const Eigen::VectorXd>& wv) noexcept {
  // The sample's mean of tau_f(v) over the plan's drive velocity, a ramp from v0 = R_q1 w'(k) to
  // v1 = R_q1 w'(k+1) (the ZOH model's force is the sample's mean): b (v0 + v1) / 2 and
  //   c v_eps (ln cosh(v1 / v_eps) - ln cosh(v0 / v_eps)) / (v1 - v0),
  // c tanh(v / v_eps) itself where v1 and v0 agree to 1e-6 v_eps. A drive reverses within a
  // sample (the tanh's width 2 v_eps passes in a few ms), so the mean is not tanh of the mean.
  const int n = model_->dof();
  const ActuationMatrix& RtT = linearizer_.terms().RtT;  // R^T T = R_q1^T
  const double b = settings_.viscous_friction, c = settings_.coulomb_friction;
  const double v_eps = settings_.coulomb_velocity;
  drive_velocity_.noalias() = RtT.transpose() * previous_plan_velocity_;  // v0
  drive_velocity_next_.noalias() = RtT.transpose() * wv.head(n);          // v1
  previous_plan_velocity_ = wv.head(n);
  for (Eigen::Index i = 0; i < drive_velocity_.size(); ++i) {
    const double v0 = drive_velocity_(i), v1 = drive_velocity_next_(i);
    double coulomb = 0.0;
    if (c > 0.0) {
      coulomb = std::abs(v1 - v0) > 1e-6 * v_eps
                    ? c * v_eps * (log_cosh(v1 / v_eps) - log_cosh(v0 / v_eps)) / (v1 - v0)
                    : c * std::tanh(0.5 * (v0 + v1) / v_eps);
    }
    drive_velocity_(i) = 0.5 * b * (v0 + v1) + coulomb;  // the mean tau_f
  }
  friction_change_ = -friction_force_;
  friction_force_.noalias() = -RtT * drive_velocity_;  // FM_f = -R^T T tau_f
  friction_change_ += friction_force_;
}

void PathController::produced_input(const InputVector& u) noexcept {
  // Anti-windup: the force the drives can produce (the allocator scales u by the same alpha).
  u_produced_ = u;
  if (linearizer_.design() != Design::kTwoStep) return;
  if (saturation_.allocate(linearizer_.terms().RtT, u, no_preference_, saturated_) ==
      AllocationStatus::kLimitHit) {
    u_produced_ *= saturated_.fm_scale;
  }
}

void PathController::disturbance_input_matrix() noexcept {
  // B_F: the ZOH input matrix of a generalized force FM. Two-step: u is FM, B_F = B. Direct:
  // u is the drive torques, B = B_F R^T T with R^T T (n x m) of full row rank, so
  // B_F = B (R^T T)^+, (R^T T)^+ = (R^T T)^T (R^T T (R^T T)^T)^-1.
  if (linearizer_.design() == Design::kTwoStep) {
    B_F_ = discrete_.B;
    return;
  }
  const ActuationMatrix& RtT = linearizer_.terms().RtT;
  const int n = model_->dof();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof> gram(n, n);
  gram.noalias() = RtT * RtT.transpose();
  Eigen::LLT<Eigen::Ref<decltype(gram)>> llt(gram);
  ActuationMatrix solved = RtT;  // (R^T T R^T T^T)^-1 R^T T, the transpose of the pseudo-inverse
  llt.solveInPlace(solved);
  pinv_RtT_ = solved.transpose();
  B_F_.noalias() = discrete_.B * pinv_RtT_;
}

void PathController::predicted_drive_step(Eigen::Ref<Eigen::VectorXd> out) const noexcept {
  const int n = model_->dof(), m = model_->arm_count();
  StateVector next(2 * n);
  next.noalias() = predicted_.A * X_;
  next.noalias() += predicted_.B * u_prev_;  // u_prev_ is u(k) after step()
  next += predicted_.d;
  const PoseVector dx = next.head(n) - X_.head(n);
  out.noalias() = linearizer_.terms().R.middleRows(n, m) * dx;
}

}  // namespace pgpc
