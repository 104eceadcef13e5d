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
  const int m = model.arm_count();
  no_preference_.setZero(m);
  saturated_.torque.setZero(m);
  u_produced_.setZero(nu);
  held_torque_.setZero(m);
  q1_joint_.setZero(m);
  dq1_joint_.setZero(m);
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
  friction_ = DriveFriction{settings_.viscous_friction, settings_.coulomb_friction,
                            settings_.coulomb_velocity};
  drive_velocity_before_.setZero(m);
  drive_velocity_.setZero(m);
  drive_velocity_next_.setZero(m);
  plan_coordinates_.setZero(model.coordinate_count());
  plan_basis_.setZero(model.coordinate_count(), n);
  friction_mean_.setZero(m);
  friction_moment_.setZero(m);
  friction_force_.setZero(n);
  friction_change_.setZero(n);
  moment_force_.setZero(n);
  known_step_.setZero(2 * n);
  applied_force_.setZero(n);
  force_gain_.setZero(n, m);
  free_.setZero(2 * n);
  free_next_.setZero(2 * n);
  w_known_.setZero(settings.law.horizon * n);
  wv_known_.setZero(settings.law.horizon * n);
}

void PathController::reset(const Eigen::Ref<const Eigen::VectorXd>& x0) {
  estimator_.reset(x0);
  observer_.reset();
  u_prev_.setZero();
  held_torque_.setZero();
  // The robot rests before the start: the plan's velocity and acceleration were zero.
  planned_velocity_.setZero();
  planned_acceleration_.setZero();
  acceleration_change_.setZero();
  drive_velocity_before_.setZero();
  drive_velocity_.setZero();
  drive_velocity_next_.setZero();
  friction_force_.setZero();
  friction_change_.setZero();
  known_step_.setZero();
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
  if (settings_.models_friction()) planned_drive_velocity(w, wv);
  read_joint_side(q1, dq1);
  if (estimator_.update(q1_joint_, dq1_joint_) != EstimateStatus::kOk) {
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
      friction_change();
      out.disturbance = observer_.extrapolate(acceleration_change_, friction_change_);
    } else {
      out.disturbance = observer_.extrapolate(acceleration_change_);
    }
    predicted_.d.noalias() += B_F_ * out.disturbance;
    if (observer_.force_trend()) force_gain_input();
  }
  predict(predicted_, X_, settings_.law.horizon, n, prediction_);
  u_before_ = u_prev_;
  const bool with_known_step = observer_.enabled() && settings_.models_friction();
  if (with_known_step) known_step_targets(w, wv);
  const LawStatus law =
      with_known_step ? law_.solve(prediction_, w_known_, wv_known_, u_prev_, u_all_, out.sqrt_J)
                      : law_.solve(prediction_, w, wv, u_prev_, u_all_, out.sqrt_J);
  if (law == LawStatus::kFailed || !u_all_.allFinite()) {
    observer_.forget();
    return out.status = ControllerStatus::kSolverFailed;
  }
  out.u = u_all_.head(nu);
  u_prev_ = out.u;
  if (observer_.enabled() || settings_.gear_stiffness > 0.0) produced_input(out.u);
  if (observer_.force_trend()) {
    // F(k) = G alpha u(k), the force the drives produce; the fit holds where the drive model's
    // friction is steep.
    if (linearizer_.design() == Design::kTwoStep) {
      applied_force_ = u_produced_;
    } else {
      applied_force_.noalias() = linearizer_.terms().RtT * u_produced_;
    }
    observer_.apply_force(applied_force_, friction_is_steep());
    out.disturbance = observer_.predicted_force();
  }
  if (with_known_step) {
    observer_.remember(discrete_, B_F_, X_, u_produced_, known_step_);
  } else if (observer_.enabled()) {
    observer_.remember(discrete_, B_F_, X_, u_produced_);
  }
  if (settings_.gear_stiffness > 0.0) {
    // tau(k) for the next reading: the drive torques of the input just computed.
    if (linearizer_.design() == Design::kTwoStep) {
      held_torque_ = saturated_.torque;
    } else {
      held_torque_ = u_produced_;
    }
  }
  return out.status = law == LawStatus::kPseudoInverse ? ControllerStatus::kPseudoInverse
                                                       : ControllerStatus::kOk;
}

void PathController::force_gain_input() noexcept {
  // B' = B + B_F D G: the force trend's share of the coming samples' force, D F(j) (G = I in
  // the two-step design, R^T T in the direct one).
  if (linearizer_.design() == Design::kTwoStep) {
    predicted_.B.noalias() += B_F_ * observer_.force_gain();
    return;
  }
  force_gain_.noalias() = observer_.force_gain() * linearizer_.terms().RtT;
  predicted_.B.noalias() += B_F_ * force_gain_;
}

bool PathController::friction_is_steep() const noexcept {
  // A drive within kSteepFrictionWidths v_eps of rest at either end of the coming sample: the
  // slope of c tanh(v / v_eps) is above 1 % of its c / v_eps at rest there.
  if (!settings_.models_friction() || !(settings_.coulomb_friction > 0.0)) return false;
  const double band = kSteepFrictionWidths * settings_.coulomb_velocity;
  return drive_velocity_.cwiseAbs().minCoeff() < band ||
         drive_velocity_next_.cwiseAbs().minCoeff() < band;
}

void PathController::planned_drive_velocity(const Eigen::Ref<const Eigen::VectorXd>& w,
                                            const Eigen::Ref<const Eigen::VectorXd>& wv) noexcept {
  // v(k+1) = R_q1(w(k+1)) w'(k+1), R_q1 the drive rows of R (3) at the planned pose; where the
  // plan leaves the workspace (the estimate will fail too), R_q1 of the last linearisation.
  const int n = model_->dof(), m = model_->arm_count();
  drive_velocity_before_ = drive_velocity_;
  drive_velocity_ = drive_velocity_next_;
  if (model_->physical_coordinates(w.head(n), plan_coordinates_) &&
      model_->null_space_basis(plan_coordinates_, plan_basis_)) {
    drive_velocity_next_.noalias() = plan_basis_.middleRows(n, m) * wv.head(n);
  } else {
    drive_velocity_next_.noalias() = linearizer_.terms().RtT.transpose() * wv.head(n);
  }
}

void PathController::read_joint_side(const Eigen::Ref<const Eigen::VectorXd>& q1,
                                     const Eigen::Ref<const Eigen::VectorXd>& dq1) noexcept {
  // q1 = q1_encoder - (tau(k-1) - tau_f(v(k))) / k,  q1' = q1'_encoder + tau_f'(v(k)) a(k) / k
  q1_joint_ = q1;
  dq1_joint_ = dq1;
  const double k = settings_.gear_stiffness;
  if (!(k > 0.0)) return;
  q1_joint_ -= held_torque_ / k;
  if (!settings_.models_friction()) return;
  for (Eigen::Index i = 0; i < q1_joint_.size(); ++i) {
    const double v = drive_velocity_(i);
    const double a = (drive_velocity_next_(i) - drive_velocity_before_(i)) / (2.0 * Ts_);
    q1_joint_(i) += friction_.torque(v) / k;
    dq1_joint_(i) += friction_.slope(v) * a / k;
  }
}

void PathController::friction_change() noexcept {
  // Over the ramp v(k) -> v(k+1) of the coming sample: FM_f = -R^T T tau_f with tau_f the mean,
  // G = -R^T T g with g the first moment (drive_friction.hpp), and e = [Ts B_F,v G; 0].
  const int n = model_->dof();
  const ActuationMatrix& RtT = linearizer_.terms().RtT;  // R^T T = R_q1^T
  for (Eigen::Index i = 0; i < drive_velocity_.size(); ++i) {
    friction_.over_ramp(drive_velocity_(i), drive_velocity_next_(i), friction_mean_(i),
                        friction_moment_(i));
  }
  friction_change_ = -friction_force_;
  friction_force_.noalias() = -RtT * friction_mean_;
  friction_change_ += friction_force_;
  moment_force_.noalias() = -RtT * friction_moment_;
  known_step_.head(n).noalias() = B_F_.bottomRows(n) * moment_force_;
  known_step_.head(n) *= Ts_;
  known_step_.tail(n).setZero();
}

void PathController::known_step_targets(const Eigen::Ref<const Eigen::VectorXd>& w,
                                        const Eigen::Ref<const Eigen::VectorXd>& wv) noexcept {
  // The prediction with e in the coming sample is the law's plus A^j e at stage j + 1; the law
  // minimises the same criterion with the targets less it.
  const int n = model_->dof();
  w_known_ = w;
  wv_known_ = wv;
  free_ = known_step_;
  for (int j = 0; j < settings_.law.horizon; ++j) {
    w_known_.segment(j * n, n) -= free_.head(n);
    wv_known_.segment(j * n, n) -= free_.tail(n);
    free_next_.noalias() = predicted_.A * free_;
    free_ = free_next_;
  }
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
  next += known_step_;  // zero without the drive model's friction
  const PoseVector dx = next.head(n) - X_.head(n);
  out.noalias() = linearizer_.terms().R.middleRows(n, m) * dx;
}

}  // namespace pgpc
