#include "sim/plant_simulator.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "config/config_node.hpp"

namespace pgpc {
namespace {

/// RK4's stability region holds the left half-disk of radius 2.6; keep a margin below it for
/// the nonlinearity (tanh friction, gear contact switching).
constexpr double kStableStepProduct = 2.0;
constexpr double kTwoPi = 6.283185307179586476925286766559;
/// Gauss-Newton iterations of the position projection (one is the rule: the drift of one
/// sub-step is ~1e-15 m and the iteration converges quadratically).
constexpr int kProjectionIterations = 3;

std::string show(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

/// Largest |lambda| of a lambda^2 + b lambda + c = 0 (a > 0, b, c >= 0).
double largest_root_modulus(double a, double b, double c) {
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return std::sqrt(c / a);
  return (b + std::sqrt(disc)) / (2.0 * a);
}

}  // namespace

const char* to_string(PlantStatus status) {
  switch (status) {
    case PlantStatus::kOk:
      return "ok";
    case PlantStatus::kTorqueLimited:
      return "torque_limited";
    case PlantStatus::kNonFinite:
      return "non_finite";
    case PlantStatus::kConstraintDrift:
      return "constraint_drift";
  }
  return "unknown";
}

double fastest_plant_mode(const RobotModel& model, const PlantConfig& config) {
  // Baumgarte: the drift obeys e'' + 2 a e' + a^2 e = 0, a double root at -a.
  double rate = config.constraint.baumgarte_rate;
  if (config.profile != PlantProfile::kWithDrives) return rate;
  const DriveEffects& d = config.drives;
  const double slope =
      d.viscous_friction + d.coulomb_friction / d.coulomb_velocity;  // max dtau_f/dv
  // M(q1_i, q1_i) does not depend on s (the link inertia about A).
  CoordinateVector s = CoordinateVector::Zero(model.coordinate_count());
  MassMatrix M(model.coordinate_count(), model.coordinate_count());
  model.mass_matrix(s, M);
  for (int i = 0; i < model.arm_count(); ++i) {
    const ArmDescription& arm = model.description().arms[static_cast<std::size_t>(i)];
    const double J = d.rotor_inertia ? arm.rotor_inertia * arm.gear_ratio * arm.gear_ratio : 0.0;
    const double Ma = M(model.q1_index(i), model.q1_index(i));
    if (!d.two_mass()) {
      if (J + Ma > 0.0) rate = std::max(rate, slope / (J + Ma));
      continue;
    }
    if (!(J > 0.0)) continue;  // configure() rejects this
    const double k_eff = d.gear_stiffness * (1.0 + (Ma > 0.0 ? J / Ma : 0.0));
    rate = std::max(rate, largest_root_modulus(J, slope + d.gear_damping, k_eff));
    rate = std::max(rate, slope / J);
  }
  return rate;
}

void PlantSimulator::configure(const RobotModel& model, const PlantConfig& config, double Ts,
                               const Eigen::Ref<const Eigen::VectorXd>& x0) {
  model_.reset();  // a configure() that throws leaves the plant unconfigured
  validate_plant_config(config);
  if (!(std::isfinite(Ts) && Ts > 0.0)) {
    throw std::invalid_argument("plant: Ts must be finite and > 0, got " + show(Ts));
  }
  const RobotDescription& desc = model.description();
  drives_ = config.profile == PlantProfile::kWithDrives;
  two_mass_ = drives_ && config.drives.two_mass();
  rigid_rotor_ = drives_ && !two_mass_ && config.drives.rotor_inertia;
  n_ = model.dof();
  m_ = model.arm_count();
  ns_ = model.coordinate_count();
  nc_ = 2 * m_;
  mt_ = two_mass_ ? m_ : 0;

  rotor_inertia_.setZero(m_);
  joint_torque_.setZero(m_);
  torque_limit_.resize(m_);
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& arm = desc.arms[static_cast<std::size_t>(i)];
    if (drives_ && config.drives.rotor_inertia) {
      rotor_inertia_(i) = arm.rotor_inertia * arm.gear_ratio * arm.gear_ratio;
    }
    if (two_mass_ && !(rotor_inertia_(i) > 0.0)) {
      throw ConfigError(desc.source + ": arms[" + std::to_string(i) +
                        "].rotor_inertia: must be > 0 for the two-mass gear model of " +
                        config.source);
    }
    torque_limit_(i) = arm.torque_limit;
  }
  // One encoder count at the joint: 2 pi / (counts ratio) [rad]; 0 = exact.
  resolution_.setZero(m_);
  for (int i = 0; i < m_; ++i) {
    const int counts = config.encoder.counts_per_revolution;
    if (drives_ && counts > 0) {
      resolution_(i) = kTwoPi / (counts * desc.arms[static_cast<std::size_t>(i)].gear_ratio);
    }
  }

  const double h = Ts / config.substeps;
  const double rate = fastest_plant_mode(model, config);
  if (rate * h > kStableStepProduct) {
    const int needed = static_cast<int>(std::ceil(rate * Ts / kStableStepProduct));
    throw ConfigError(config.source + ": substeps: " + std::to_string(config.substeps) +
                      " gives the sub-step h = " + show(h) + " s, but the fastest plant mode (" +
                      show(rate) + " 1/s) needs h <= " + show(kStableStepProduct / rate) +
                      " s for RK4: use substeps >= " + std::to_string(needed));
  }

  if (x0.size() != n_ || !x0.allFinite()) {
    throw std::invalid_argument("plant: x0 must have " + std::to_string(n_) +
                                " finite entries, got " + std::to_string(x0.size()));
  }

  model_.emplace(model);
  config_ = config;
  Ts_ = Ts;
  h_ = h;
  tau_.setZero(m_);
  substep_pose_.setZero(n_, config.substeps);

  const int ny = 2 * ns_ + 2 * mt_;
  for (StateVector* v : {&y_, &y_start_, &y_stage_, &k1_, &k2_, &k3_, &k4_}) v->setZero(ny);
  // The decompositions are of fixed capacity: compute() sizes them without the heap.
  dds_.setZero(ns_);
  kkt_.configure(n_, m_);
  M_.setZero(ns_, ns_);
  Phi_.setZero(nc_, ns_);
  W_.setZero(ns_, nc_);
  Phi_t_.setZero(ns_, nc_);
  g_.setZero(ns_);
  z_.setZero(ns_);
  f_.setZero(nc_);
  gamma_.setZero(nc_);
  mu_.setZero(nc_);
  residual_.setZero(nc_);
  correction_.setZero(ns_);

  rng_.seed(config.encoder.seed);
  has_spare_gaussian_ = false;
  spare_gaussian_ = 0.0;
  sample_ = 0;
  torque_limited_count_ = non_finite_count_ = constraint_drift_count_ = 0;
  frozen_reading_valid_ = false;

  try {
    set_state(x0, Eigen::VectorXd::Zero(n_));
  } catch (...) {
    model_.reset();
    throw;
  }
  if (!coordinate_accelerations(DriveVector::Zero(m_), correction_)) {
    model_.reset();
    throw std::invalid_argument(desc.source +
                                ": the DAE is not solvable at x0 (mass matrix not positive "
                                "definite, massless links?)");
  }
}

void PlantSimulator::set_state(const Eigen::Ref<const Eigen::VectorXd>& x,
                               const Eigen::Ref<const Eigen::VectorXd>& dx) {
  if (!configured()) throw std::logic_error("plant: set_state() before configure()");
  if (x.size() != n_ || dx.size() != n_ || !x.allFinite() || !dx.allFinite()) {
    throw std::invalid_argument("plant: the pose and its rate need " + std::to_string(n_) +
                                " finite entries");
  }
  CoordinateVector s(ns_);
  NullSpaceBasis R(ns_, n_);
  if (!model_->physical_coordinates(x, s)) {
    throw std::invalid_argument("plant: the pose is outside the workspace");
  }
  if (!model_->null_space_basis(s, R)) {
    throw std::invalid_argument("plant: the pose is at a leg singularity");
  }
  y_.segment(0, ns_) = s;
  y_.segment(ns_, ns_).noalias() = R * dx;
  if (two_mass_) {
    y_.segment(2 * ns_, m_) = s.segment(n_, m_);
    y_.segment(2 * ns_ + m_, m_) = y_.segment(ns_ + n_, m_);
  }
}

Eigen::Ref<const Eigen::VectorXd> PlantSimulator::motor_angles() const {
  return two_mass_ ? y_.segment(2 * ns_, m_) : y_.segment(n_, m_);
}

Eigen::Ref<const Eigen::VectorXd> PlantSimulator::motor_velocities() const {
  return two_mass_ ? y_.segment(2 * ns_ + m_, m_) : y_.segment(ns_ + n_, m_);
}

double PlantSimulator::friction(double v) const noexcept {
  const DriveEffects& d = config_.drives;
  return d.viscous_friction * v + d.coulomb_friction * std::tanh(v / d.coulomb_velocity);
}

double PlantSimulator::gear_torque(double delta, double delta_rate) const noexcept {
  const DriveEffects& d = config_.drives;
  const double half = 0.5 * d.backlash;
  if (half <= 0.0) return d.gear_stiffness * delta + d.gear_damping * delta_rate;
  if (std::abs(delta) <= half) return 0.0;  // in the gap: the teeth do not touch
  const double side = delta > 0.0 ? 1.0 : -1.0;
  const double torque = d.gear_stiffness * (delta - side * half) + d.gear_damping * delta_rate;
  // Teeth push, never pull: a separating damper force does not make the contact sticky.
  return torque * side > 0.0 ? torque : 0.0;
}

void PlantSimulator::drive_effects(const StateVector& y, const DriveVector& tau,
                                   StateVector& dy) noexcept {
  for (int i = 0; i < m_; ++i) {
    const int j = model_->q1_index(i);
    double drive = tau(i);  // tau_q1 of (1): what acts on the joint
    if (two_mass_) {
      const double theta = y(2 * ns_ + i), dtheta = y(2 * ns_ + m_ + i);
      const double gear = gear_torque(theta - y(j), dtheta - y(ns_ + j));
      drive = gear;
      dy(2 * ns_ + i) = dtheta;
      dy(2 * ns_ + m_ + i) = (tau(i) - friction(dtheta) - gear) / rotor_inertia_(i);
    } else if (drives_) {
      drive -= friction(y(ns_ + j));
    }
    joint_torque_(i) = drive;
  }
}

bool PlantSimulator::evaluate(const StateVector& y, const DriveVector& tau,
                              StateVector& dy) noexcept {
  drive_effects(y, tau, dy);
  if (!(dense_reference_ ? dense_accelerations(y) : block_accelerations(y))) return false;
  dy.segment(0, ns_) = y.segment(ns_, ns_);
  dy.segment(ns_, ns_) = dds_;
  return true;
}

bool PlantSimulator::block_accelerations(const StateVector& y) noexcept {
  const auto s = y.segment(0, ns_);
  const auto ds = y.segment(ns_, ns_);
  model_->block_terms(s, ds, terms_);
  const double a = config_.constraint.baumgarte_rate;
  for (int i = 0; i < m_; ++i) {
    ArmTerms& t = terms_.arms[static_cast<std::size_t>(i)];
    if (rigid_rotor_) t.M(0, 0) += rotor_inertia_(i);
    t.g(0) += joint_torque_(i);  // g + T tau_q1
    // gamma_i = -(dPhi_s/dt s')_i - 2 a (Phi_s s')_i - a^2 f_i(s)
    Eigen::Vector2d gamma = -t.rate_product;
    if (a > 0.0) {
      const Eigen::Vector2d dq(ds(model_->q1_index(i)), ds(model_->q2_index(i)));
      Eigen::Vector2d velocity = t.Phi_q * dq;
      for (int k = 0; k < n_; ++k) velocity += t.Phi_x.col(k) * ds(k);
      gamma -= (2.0 * a) * velocity + (a * a) * t.f;
    }
    gamma_.segment<2>(2 * i) = gamma;
  }
  return kkt_.accelerations(terms_, gamma_, dds_);
}

bool PlantSimulator::dense_accelerations(const StateVector& y) noexcept {
  const auto s = y.segment(0, ns_);
  const auto ds = y.segment(ns_, ns_);
  const RobotModel& model = *model_;

  model.mass_matrix(s, M_);
  model.right_side(s, ds, g_);
  for (int i = 0; i < m_; ++i) {
    const int j = model.q1_index(i);
    if (rigid_rotor_) M_(j, j) += rotor_inertia_(i);
    g_(j) += joint_torque_(i);  // g + T tau_q1
  }

  // gamma = -(dPhi_s/dt) s' - 2 a Phi_s s' - a^2 f(s)
  const double a = config_.constraint.baumgarte_rate;
  model.constraint_jacobian(s, Phi_);
  model.constraint_rate_product(s, ds, gamma_);
  gamma_ = -gamma_;
  if (a > 0.0) {
    model.constraints(s, f_);
    gamma_.noalias() -= (2.0 * a) * (Phi_ * ds);
    gamma_ -= (a * a) * f_;
  }

  M_llt_.compute(M_);
  if (M_llt_.info() != Eigen::Success) return false;
  W_ = Phi_.transpose();
  M_llt_.matrixL().solveInPlace(W_);  // W = L^-1 Phi^T
  z_ = g_;
  M_llt_.matrixL().solveInPlace(z_);  // z = L^-1 (g + T tau)
  W_qr_.compute(W_);                  // W = Q [U; 0], Phi M^-1 Phi^T = U^T U
  const auto U = W_qr_.matrixQR().topLeftCorner(nc_, nc_).triangularView<Eigen::Upper>();
  mu_ = gamma_;
  mu_.noalias() -= W_.transpose() * z_;
  U.transpose().solveInPlace(mu_);
  U.solveInPlace(mu_);
  z_.noalias() += W_ * mu_;
  M_llt_.matrixU().solveInPlace(z_);  // s'' = L^-T (z + W mu)
  dds_ = z_;
  return true;
}

void PlantSimulator::minimum_norm_correction(const ConstraintVector& rhs,
                                             CoordinateVector& delta) noexcept {
  // Phi^T = Q [U; 0] => Phi Phi^T = U^T U; delta = Phi^T (U^T U)^-1 rhs.
  const auto U = projection_qr_.matrixQR().topLeftCorner(nc_, nc_).triangularView<Eigen::Upper>();
  residual_ = rhs;
  U.transpose().solveInPlace(residual_);
  U.solveInPlace(residual_);
  delta.noalias() = Phi_t_ * residual_;
}

bool PlantSimulator::project(StateVector& y) noexcept {
  if (!dense_reference_) return project_blocks(y);
  project_dense(y);  // a rank-deficient Phi_s shows as a non-finite state
  return true;
}

bool PlantSimulator::project_blocks(StateVector& y) noexcept {
  auto s = y.segment(0, ns_);
  auto ds = y.segment(ns_, ns_);
  const RobotModel& model = *model_;
  bool current = false;  // terms_ holds f and Phi_s at s
  for (int it = 0; it < kProjectionIterations; ++it) {
    model.constraint_blocks(s, terms_);
    current = true;
    double drift = 0.0;
    for (int i = 0; i < m_; ++i) {
      drift = std::max(drift, terms_.arms[static_cast<std::size_t>(i)].f.lpNorm<Eigen::Infinity>());
      residual_.segment<2>(2 * i) = terms_.arms[static_cast<std::size_t>(i)].f;
    }
    if (!(drift > config_.constraint.projection_tolerance)) break;
    if (!kkt_.minimum_norm_solution(terms_, residual_, correction_)) return false;
    s -= correction_;
    current = false;
  }
  if (!current) model.constraint_blocks(s, terms_);
  for (int i = 0; i < m_; ++i) {  // Phi_s s'
    const ArmTerms& t = terms_.arms[static_cast<std::size_t>(i)];
    const Eigen::Vector2d dq(ds(model.q1_index(i)), ds(model.q2_index(i)));
    Eigen::Vector2d velocity = t.Phi_q * dq;
    for (int k = 0; k < n_; ++k) velocity += t.Phi_x.col(k) * ds(k);
    residual_.segment<2>(2 * i) = velocity;
  }
  if (!kkt_.minimum_norm_solution(terms_, residual_, correction_)) return false;
  ds -= correction_;
  return true;
}

void PlantSimulator::project_dense(StateVector& y) noexcept {
  auto s = y.segment(0, ns_);
  auto ds = y.segment(ns_, ns_);
  const RobotModel& model = *model_;
  for (int it = 0; it < kProjectionIterations; ++it) {
    model.constraints(s, f_);
    if (!(f_.lpNorm<Eigen::Infinity>() > config_.constraint.projection_tolerance)) break;
    model.constraint_jacobian(s, Phi_);
    Phi_t_ = Phi_.transpose();
    projection_qr_.compute(Phi_t_);
    minimum_norm_correction(f_, correction_);
    s -= correction_;
  }
  model.constraint_jacobian(s, Phi_);
  Phi_t_ = Phi_.transpose();
  projection_qr_.compute(Phi_t_);
  f_.noalias() = Phi_ * ds;
  minimum_norm_correction(f_, correction_);
  ds -= correction_;
}

bool PlantSimulator::coordinate_accelerations(const Eigen::Ref<const Eigen::VectorXd>& drive_torque,
                                              Eigen::Ref<Eigen::VectorXd> dds) noexcept {
  assert(configured() && drive_torque.size() == m_ && dds.size() == ns_);
  DriveVector tau = drive_torque;
  if (!evaluate(y_, tau, k1_)) return false;
  dds = k1_.segment(ns_, ns_);
  return dds.allFinite();
}

PlantStatus PlantSimulator::step(const Eigen::Ref<const Eigen::VectorXd>& drive_torque) noexcept {
  assert(configured());
  PlantStatus status = PlantStatus::kOk;
  if (drive_torque.size() != m_ || !drive_torque.allFinite()) {
    tau_.setZero();  // never integrate a broken command
    status = PlantStatus::kNonFinite;
  } else {
    tau_ = drive_torque;
    for (int i = 0; i < m_; ++i) {
      const double limited = std::clamp(tau_(i), -torque_limit_(i), torque_limit_(i));
      if (limited != tau_(i)) status = PlantStatus::kTorqueLimited;
      tau_(i) = limited;
    }
    if (status == PlantStatus::kTorqueLimited) ++torque_limited_count_;
  }

  y_start_ = y_;
  bool solvable = true;
  const double h = h_;
  for (int k = 0; k < config_.substeps && solvable; ++k) {
    solvable = evaluate(y_, tau_, k1_);
    y_stage_ = y_ + (0.5 * h) * k1_;
    solvable = solvable && evaluate(y_stage_, tau_, k2_);
    y_stage_ = y_ + (0.5 * h) * k2_;
    solvable = solvable && evaluate(y_stage_, tau_, k3_);
    y_stage_ = y_ + h * k3_;
    solvable = solvable && evaluate(y_stage_, tau_, k4_);
    y_ += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
    if (config_.constraint.projection) solvable = solvable && project(y_);
    substep_pose_.col(k) = y_.head(n_);
  }
  ++sample_;

  if (!solvable || !y_.allFinite()) {
    y_ = y_start_;  // hold the last finite state
    ++non_finite_count_;
    return PlantStatus::kNonFinite;
  }
  if (status == PlantStatus::kNonFinite) ++non_finite_count_;
  if (!(constraint_error() <= config_.constraint.drift_limit)) {
    ++constraint_drift_count_;
    if (status != PlantStatus::kNonFinite) status = PlantStatus::kConstraintDrift;
  }
  return status;
}

double PlantSimulator::gaussian() noexcept {
  // Box-Muller on the fully specified mt19937_64: the same numbers on every standard library
  // (std::normal_distribution's algorithm is implementation-defined).
  if (has_spare_gaussian_) {
    has_spare_gaussian_ = false;
    return spare_gaussian_;
  }
  const double u1 = 1.0 - static_cast<double>(rng_() >> 11) * 0x1.0p-53;  // (0, 1]
  const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;        // [0, 1)
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_gaussian_ = r * std::sin(kTwoPi * u2);
  has_spare_gaussian_ = true;
  return r * std::cos(kTwoPi * u2);
}

void PlantSimulator::measure(Eigen::Ref<Eigen::VectorXd> q1,
                             Eigen::Ref<Eigen::VectorXd> dq1) noexcept {
  assert(configured() && q1.size() == m_ && dq1.size() == m_);
  q1 = motor_angles();
  dq1 = motor_velocities();
  if (!drives_) return;
  const EncoderModel& e = config_.encoder;
  for (int i = 0; i < m_; ++i) {
    q1(i) += e.angle_noise * gaussian();
    dq1(i) += e.velocity_noise * gaussian();
    if (resolution_(i) > 0.0) q1(i) = resolution_(i) * std::round(q1(i) / resolution_(i));
  }
  // A stuck counter: the reading of the moment it froze, velocity 0.
  const int frozen = e.freeze_drive;
  if (frozen >= 0 && frozen < m_ && time() >= e.freeze_at) {
    if (!frozen_reading_valid_) {
      frozen_reading_ = q1(frozen);
      frozen_reading_valid_ = true;
    }
    q1(frozen) = frozen_reading_;
    dq1(frozen) = 0.0;
  }
}

double PlantSimulator::energy() const noexcept {
  const auto s = y_.segment(0, ns_);
  const auto ds = y_.segment(ns_, ns_);
  double E = model_->kinetic_energy(s, ds) + model_->potential_energy(s);
  for (int i = 0; i < m_; ++i) {
    const int j = model_->q1_index(i);
    if (rigid_rotor_) E += 0.5 * rotor_inertia_(i) * ds(j) * ds(j);
    if (two_mass_) {
      const double dtheta = y_(2 * ns_ + m_ + i);
      const double delta = y_(2 * ns_ + i) - s(j);
      const double half = 0.5 * config_.drives.backlash;
      const double stretch = std::abs(delta) > half ? std::abs(delta) - half : 0.0;
      E += 0.5 * rotor_inertia_(i) * dtheta * dtheta +
           0.5 * config_.drives.gear_stiffness * stretch * stretch;
    }
  }
  return E;
}

double PlantSimulator::constraint_error() const noexcept {
  ConstraintVector f(nc_);
  model_->constraints(y_.segment(0, ns_), f);
  return f.norm();
}

double PlantSimulator::velocity_constraint_error() const noexcept {
  ConstraintJacobian Phi(nc_, ns_);
  model_->constraint_jacobian(y_.segment(0, ns_), Phi);
  ConstraintVector v(nc_);
  v.noalias() = Phi * y_.segment(ns_, ns_);
  return v.norm();
}

}  // namespace pgpc
