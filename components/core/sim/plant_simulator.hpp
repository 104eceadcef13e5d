#pragma once
// Plant simulator: integrates the robot's DAE (1) in physical coordinates s = [x, q1, q2], plus
// the drive and gear effects of the plant profile, on a code path of its own (it never uses the
// reduced ODE (2) that the controller linearises; R serves only to build a consistent initial
// velocity s' = R x').
//
// Ports (sample k, period Ts; the plant owns the sample clock):
//   in   drive_torque  (m)  [N m]   at the joints (gear output), held over [t_k, t_k+1] (ZOH);
//                                   clamped to arms[i].torque_limit, non-finite -> zero torque
//   out  q1            (m)  [rad]   encoder angles at t_k, expressed at the joint
//   out  dq1           (m)  [rad/s] drive velocities at t_k, at the joint
//   evaluation only (never sent to the controller): true pose x, s, s', energy, constraint error.
//
// Dynamics, per evaluation (index-1 form of (1) with Baumgarte stabilisation, rate a):
//   M(s) s'' - Phi_s^T mu = g(s, s') + T tau_q1
//   Phi_s s''             = -(dPhi_s/dt) s' - 2 a Phi_s s' - a^2 f(s) = gamma
// solved without forming Phi M^-1 Phi^T: M = L L^T, W = L^-1 Phi_s^T, W = Q [U; 0] (QR),
// so Phi M^-1 Phi^T = U^T U and
//   z = L^-1 (g + T tau_q1),  U^T U mu = gamma - W^T z,  s'' = L^-T (z + W mu).
// The solve runs in the block structure of (1) (BlockKktSolver: M block diagonal, one 2x2 block
// per arm, Phi_s = [Phi_x | diag(Phi_q,i)]), exactly and in O(m^2 n); the dense route (Eigen's
// LLT and HouseholderQR on the assembled matrices) is kept as the tests' reference
// (use_dense_reference()). Both solve (1) at any state, on the constraint manifold or off it
// (the RK4 stages are off it), so neither is the reduced ODE (2).
// tau_q1 is the drive torque (ideal), the drive torque less friction (rigid gear), or the gear
// torque of the two-mass model (see DriveEffects). Integration: classical RK4, `substeps` per
// sample, then a Gauss-Newton minimum-norm projection of s onto f(s) = 0 and of s' onto
// Phi_s s' = 0 after every sub-step (the same block solve with M = I).
//
// Stability of the sub-step (two-mass model): the rotor J_m = J ratio^2 on the gear spring k
// against the joint inertia M(q1, q1) = M_a, with the largest friction slope
// c_v = b + c / v_eps and gear damping d, has the modes
//   J_m lambda^2 + (c_v + d) lambda + k (1 + J_m / M_a) = 0   (teeth in contact),
//   lambda = -c_v / J_m                                         (in the backlash gap).
// RK4 is stable for |lambda h| <= 2.6 (the half-disk its stability region contains);
// configure() requires |lambda|_max h <= 2 and throws otherwise, naming the substeps needed.
// For the shipped robots with config/plants/with_drives.yaml (J_m = 4e-4 kg m^2, k = 5e3 N m/rad,
// c / v_eps = 1.5 N m s/rad) the modes are 3.6e3 1/s (contact) and 3.75e3 1/s (gap), so
// h <= 5.3e-4 s, substeps >= 19 at Ts = 0.01 s; the file uses 40 (|lambda h| = 0.94). Measured
// on planar_4rrr: 14 sub-steps (|lambda h| = 2.7) still integrate correctly, 13 do not.

#include <cstdint>
#include <optional>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

#include "robot/robot_model.hpp"
#include "sim/block_kkt_solver.hpp"
#include "sim/plant_config.hpp"

namespace pgpc {

enum class PlantStatus {
  kOk,
  kTorqueLimited,    ///< some entry of the command exceeded its torque limit and was clamped
  kNonFinite,        ///< the command was not finite (or of the wrong size) and zero torque was
                     ///< applied instead, or the integration produced a non-finite state (then
                     ///< the state is held at its last finite value)
  kConstraintDrift,  ///< |f(s)| exceeds constraint.drift_limit after the step
};

const char* to_string(PlantStatus status);

/// |lambda|_max [1/s] of the fastest drive/gear/stabilisation mode (see the header comment);
/// the RK4 sub-step h must satisfy |lambda|_max h <= 2. Zero for the ideal plant without
/// Baumgarte stabilisation.
double fastest_plant_mode(const RobotModel& model, const PlantConfig& config);

class PlantSimulator {
 public:
  /// Size of the integrated state [s, s', theta, theta'] (theta: two-mass motor angles).
  static constexpr int kMaxState = 2 * kMaxCoordinates + 2 * kMaxArms;
  using StateVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxState, 1>;

  /// Sets up the plant at rest at pose x0 (motors centred in their backlash), sample 0, t = 0,
  /// and seeds the noise generator. Copies the model. Allocates; throws ConfigError for a bad
  /// or unstable config (naming the key), std::invalid_argument for a bad Ts or x0.
  void configure(const RobotModel& model, const PlantConfig& config, double Ts,
                 const Eigen::Ref<const Eigen::VectorXd>& x0);

  /// Evaluation and tests: moves the plant to pose x with the consistent velocity s' = R x'
  /// (motors at q1 with q1', gear unloaded); time, sample and noise state are kept.
  /// Throws std::invalid_argument when x is unreachable or singular.
  void set_state(const Eigen::Ref<const Eigen::VectorXd>& x,
                 const Eigen::Ref<const Eigen::VectorXd>& dx);

  /// Integrates [t_k, t_k+1] with drive_torque held (after the safety checks of PlantStatus).
  /// Allocation-free; the most severe status wins (kNonFinite, kConstraintDrift, kTorqueLimited).
  PlantStatus step(const Eigen::Ref<const Eigen::VectorXd>& drive_torque) noexcept;

  /// Encoder readings at t_k (the current state), at the joint. with_drives: the motor angle in
  /// the two-mass model (q1 otherwise) plus Gaussian noise, then quantised to the encoder grid
  /// (the counter only ever reports whole counts); the velocity is the true motor/joint velocity
  /// plus Gaussian noise, not quantised: a difference of counts over Ts (7.7e-3 rad/s per count
  /// at 4096 counts, ratio 20, Ts = 0.01 s) is far coarser than the speed estimate a drive
  /// reports. Fresh noise is drawn at every call. Ideal: the exact q1 and q1'.
  void measure(Eigen::Ref<Eigen::VectorXd> q1, Eigen::Ref<Eigen::VectorXd> dq1) noexcept;

  /// Evaluation: s'' of the DAE at the current state for drive_torque (unclamped, no step).
  /// False when the mass matrix is not positive definite or the result is not finite.
  bool coordinate_accelerations(const Eigen::Ref<const Eigen::VectorXd>& drive_torque,
                                Eigen::Ref<Eigen::VectorXd> dds) noexcept;

  /// Tests and benchmarks: solve (1) and the projection's systems by the dense reference route
  /// (LLT of the assembled M, QR of L^-1 Phi_s^T and of Phi_s^T) instead of the block-structured
  /// one: the same equations, the same results to rounding, about four times slower.
  void use_dense_reference(bool dense) noexcept { dense_reference_ = dense; }

  // --- Evaluation only (never sent to the controller) ---
  bool configured() const { return model_.has_value(); }
  const RobotModel& model() const { return *model_; }
  const PlantConfig& config() const { return config_; }
  double sample_time() const { return Ts_; }
  double sub_step() const { return h_; }
  /// True pose x and its rate x' (rows 0..n-1 of s and s', since R_x = I).
  Eigen::Ref<const Eigen::VectorXd> true_pose() const { return y_.segment(0, n_); }
  Eigen::Ref<const Eigen::VectorXd> true_velocity() const { return y_.segment(ns_, n_); }
  Eigen::Ref<const Eigen::VectorXd> coordinates() const { return y_.segment(0, ns_); }
  Eigen::Ref<const Eigen::VectorXd> coordinate_rates() const { return y_.segment(ns_, ns_); }
  /// Motor angles theta at the joint (motor angle / ratio) and their rates; q1, q1' when the
  /// gear is rigid.
  Eigen::Ref<const Eigen::VectorXd> motor_angles() const;
  Eigen::Ref<const Eigen::VectorXd> motor_velocities() const;
  /// The torque integrated over the last sample (after clamping or zeroing) [N m].
  const DriveVector& applied_torque() const { return tau_; }
  /// The true pose after each sub-step of the last step(): column j is x(t_k + (j + 1) h),
  /// n x substeps (evaluation only: the error between the samples).
  const Eigen::MatrixXd& substep_poses() const { return substep_pose_; }
  /// Kinetic + potential energy of the links [J]; plus the rotors' kinetic energy and the gear
  /// springs' energy with drives.
  double energy() const noexcept;
  /// |f(s)|_2 [m] and |Phi_s s'|_2 [m/s].
  double constraint_error() const noexcept;
  double velocity_constraint_error() const noexcept;
  /// Joint angle of one encoder count of each drive, 2 pi / (counts ratio) [rad]; 0 when exact.
  const DriveVector& encoder_resolution() const { return resolution_; }
  bool two_mass() const { return two_mass_; }
  double time() const { return static_cast<double>(sample_) * Ts_; }
  std::uint64_t sample() const { return sample_; }
  int torque_limited_count() const { return torque_limited_count_; }
  int non_finite_count() const { return non_finite_count_; }
  int constraint_drift_count() const { return constraint_drift_count_; }

 private:
  /// dy = F(y) for the drive torque tau_ (the right side the RK4 integrates); false when M is
  /// not positive definite.
  bool evaluate(const StateVector& y, const DriveVector& tau, StateVector& dy) noexcept;
  /// tau_q1 of (1) for every arm into joint_torque_, and the motor rates into dy (two-mass).
  void drive_effects(const StateVector& y, const DriveVector& tau, StateVector& dy) noexcept;
  /// s'' of (1) with joint_torque_ into dds_: block-structured, or the dense reference.
  bool block_accelerations(const StateVector& y) noexcept;
  bool dense_accelerations(const StateVector& y) noexcept;
  /// Gauss-Newton minimum-norm projection of s onto f(s) = 0, then s' onto Phi_s s' = 0; false
  /// when Phi_s has lost rank (block route; the dense one then leaves a non-finite state).
  bool project(StateVector& y) noexcept;
  bool project_blocks(StateVector& y) noexcept;
  void project_dense(StateVector& y) noexcept;
  /// Phi_s^T (Phi_s Phi_s^T)^-1 rhs at the Jacobian factorised in projection_qr_, into rhs's
  /// space of coordinates: the minimum-norm solution of Phi_s delta = rhs.
  void minimum_norm_correction(const ConstraintVector& rhs, CoordinateVector& delta) noexcept;
  /// Friction torque at joint velocity v [N m].
  double friction(double v) const noexcept;
  /// Gear torque for the twist delta = theta - q1 and its rate [N m].
  double gear_torque(double delta, double delta_rate) const noexcept;
  double gaussian() noexcept;

  using TransposedJacobian =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCoordinates, kMaxConstraints>;

  std::optional<RobotModel> model_;
  PlantConfig config_;
  double Ts_ = 0.0;
  double h_ = 0.0;
  int n_ = 0, m_ = 0, ns_ = 0, nc_ = 0, mt_ = 0;
  bool drives_ = false;       // profile with_drives
  bool rigid_rotor_ = false;  // rotor inertia added to M(q1, q1)
  bool two_mass_ = false;
  bool dense_reference_ = false;
  DriveVector rotor_inertia_;  // J ratio^2 at the joint [kg m^2]
  DriveVector torque_limit_;
  DriveVector tau_;
  DriveVector resolution_;
  Eigen::MatrixXd substep_pose_;  // n x substeps, sized at configure()

  // State [s, s', theta, theta'] and the RK4 stages.
  StateVector y_, y_start_, y_stage_, k1_, k2_, k3_, k4_;

  // Evaluation workspace: shared, block-structured route, dense reference route.
  DriveVector joint_torque_;  // tau_q1 [N m]
  CoordinateVector dds_;
  BlockTerms terms_;
  BlockKktSolver kkt_;
  MassMatrix M_;
  Eigen::LLT<MassMatrix> M_llt_;
  ConstraintJacobian Phi_;
  TransposedJacobian W_;
  Eigen::HouseholderQR<TransposedJacobian> W_qr_;
  CoordinateVector g_, z_;
  ConstraintVector f_, gamma_, mu_;

  // Projection workspace.
  TransposedJacobian Phi_t_;
  Eigen::HouseholderQR<TransposedJacobian> projection_qr_;
  ConstraintVector residual_;
  CoordinateVector correction_;

  std::mt19937_64 rng_;
  bool has_spare_gaussian_ = false;
  double spare_gaussian_ = 0.0;

  std::uint64_t sample_ = 0;
  bool frozen_reading_valid_ = false;  // encoder.freeze: the reading held
  double frozen_reading_ = 0.0;
  int torque_limited_count_ = 0;
  int non_finite_count_ = 0;
  int constraint_drift_count_ = 0;
};

}  // namespace pgpc
