#pragma once
// The GPC path controller of one sample: drive measurements and the preview window in, the
// controller's input u(k) out (FM in the two-step design, drive torques in the direct one).
//
//   measurement (q1, q1') -> StateEstimator -> X^ = [x^, x^']
//   X^, u(k-1) -> Linearizer -> (6) -> predict -> (7, 8) -> PredictiveLaw -> (11) or (13-16)
//   X^ -> DisturbanceObserver -> d^ -> f of (7) shifted by B_F d^ at every stage
//   (observer.acceleration_trend: by B_F d_p, d_p = d^ + Theta (a(k) - a(k-1)), a(k) the
//   planned acceleration over the coming sample, (v_ref(k+1) - v_ref(k)) / Ts from w';
//   observer.force_trend, the default's: by B_F (d^ - D F(k-1)), and B by B_F D G, the force
//   the model lacks moving with the generalized force F = G u the law decides, G = I two-step,
//   R^T T direct; disturbance_observer.hpp)
//
// The force trend's fit is held for a sample in which a drive's planned velocity, at either
// end, lies within kSteepFrictionWidths = 3 v_eps of rest (a drive model with Coulomb friction,
// below): the tanh's slope there (c / v_eps = 30 N m s/rad at rest) turns a velocity error
// into a force change the fit would read as inertia. Measured (with_drives without backlash,
// exact encoders, drive model): at the start from rest the first pair gave D_xx = +0.05 (a
// lighter plant) and the start-up error 1.08 um; held, 0.645 um (0.857 um without the trend).
//
// Anti-windup (two-step design, observer on): the observer remembers the generalized force the
// drives can produce, alpha u(k), alpha the largest fraction of u(k) within the torque limits
// (what the allocator produces, DriveAllocator's kLimitHit). Remembering u(k) itself made the
// observer read the shortfall as a disturbance, add it to the next u, and wind up without bound
// (the with_drives plant with backlash: FM of 9e3 N, a following-error fault).
//
// Gear twist (ControllerSettings::gear_stiffness k > 0): the encoders read the motor, whose
// angle at the joint is q1 + tau_g / k on a two-mass gear (tau_g the torque the gear carries).
// Invisible to any estimate from those encoders alone, the twist is known to the controller
// from its own input: over the sample that ended the drives applied tau(k-1) (held), and in the
// quasi-static gear tau_g = tau(k-1) - tau_f(v(k)) (the motor's friction at the reading, when
// the drive model declares it; the rotor's inertia takes a few per cent, and the gear's
// resonance, far above the band, rings out within the sample). So the estimator reads
//   q1(k)  = q1_encoder(k)  - (tau(k-1) - tau_f(v(k))) / k,
//   q1'(k) = q1'_encoder(k) + tau_f'(v(k)) a(k) / k,
// tau(k-1) the drive torques the controller's input gives: the direct design's u itself; in the
// two-step design the minimum-norm allocation of alpha u(k-1) (17), the torque limits applied;
// v(k) and a(k) = (v(k+1) - v(k-1)) / (2 Ts) the plan's drive velocity and acceleration (below).
// The second line takes out the twist's rate, d(tau_g / k)/dt = -tau_f'(v) a / k with tau held:
// where a drive reverses, tau_f sweeps 2c within a few ms and the motor's velocity leaves the
// joint's by up to 1e-3 rad/s (0.5 mm/s at a 0.5 m link), which, read as the joint's, the
// observer took for a force.
// An antibacklash preload lies in the null space of R^T T and twists the drives in a direction
// the least-squares pose of (4) does not see, so it needs no term. Measured on the laboratory
// robot (with_drives, no backlash, exact encoders, k = 3e5 N m/rad): the estimate error
// 9.25 -> 0.76 um with the gears alone, 0.072 um with the friction (README's offset-free table).
//
// Drive friction (ControllerSettings::coulomb_friction, viscous_friction > 0; needs the observer
// and the tracking criterion): tau_f = b v + c tanh(v / v_eps) at each drive, over the plan's
// drive velocity in the coming sample, a ramp from v(k) to v(k+1),
//   v(j) = R_q1(w(j)) w'(j),
// the drive velocities of the planned pose and velocity (R_q1 at the planned pose, not at the
// estimate: over a sample R_q1 itself changes the drive velocity by R_q1' x' Ts, a few v_eps
// where a drive reverses, enough to put the reversal in the wrong sample). Its generalized force
// FM_f(s) = -R^T T tau_f(v(s)), s in [0, 1] over the sample, enters the prediction twice:
//   - its mean (friction_change()): d^ is the whole force of the sample that ended, so the
//     observer's prediction adds the change FM_f(k) - FM_f(k-1) (extrapolate's known change);
//     at rest the plan's v = 0 takes the Coulomb force of the motion out of d^;
//   - its first moment G = integral of (1/2 - s) FM_f(s) ds: a force that changes within the
//     sample (a drive reversing: tau_f changes sign by 2c) moves the pose at the sample's end by
//     Ts^2 M^-1 G beyond its mean's share (the ZOH's position rows, to first order in Ts Ac):
//     the known state increment of the coming sample e = [Ts B_F,v G; 0] (B_F,v = Ts M^-1 the
//     velocity rows of B_F), in the law's prediction (the targets less its free response
//     A^j e, j = 0..N-1) and in the observer's.
// Measured (as above; the ideal plant 0.619 um): tracking 8.38 um with the gears alone; with the
// friction, 3.03 um with its mean at R_q1 of the estimate, 2.69 um at the planned pose, 2.58 um
// with the twist at the reading's friction, 2.15 um with the moment, 0.857 um with the twist's
// rate too (README's offset-free table; disturbance_observer.hpp what was tried besides).
//
// Two criteria (ControllerSettings::criterion):
//   kPaper     (9) exactly, no observer unless asked for: the reproduction of Figs. 3-5.
//   kTracking  the default: (9) plus the planned velocities at the samples, weight
//              q_v = (velocity_samples Ts)^2 (predictive_law.hpp says why: (9) alone rings at
//              the sampling frequency), and the disturbance observer on (offset-free action
//              against the forces the model lacks: friction, rotor inertia, a model error).
//
// Ports (the DDS process maps them to topics):
//   in:  q1 [rad], q1' [rad/s] (m each), w = w(k+1..k+N) [m, rad] (N n), w' the planned
//        velocities at the same samples [m/s, rad/s] (N n; read by the tracking criterion)
//   out: u(k) (n_u), pose and velocity estimates, sqrt(J), status
// configure() allocates and throws; step() is noexcept and allocates nothing.

#include <Eigen/Core>

#include "control/disturbance_observer.hpp"
#include "control/drive_allocation.hpp"
#include "control/drive_friction.hpp"
#include "control/linear_model.hpp"
#include "control/predictive_law.hpp"
#include "control/state_estimator.hpp"

namespace pgpc {

enum class Criterion { kPaper, kTracking };

/// The force trend's hold: a drive within this many v_eps of rest (above).
inline constexpr double kSteepFrictionWidths = 3.0;

struct ControllerSettings {
  Design design = Design::kTwoStep;
  LawSettings law;  ///< law.velocity_weight is set by configure() from the criterion
  Criterion criterion = Criterion::kPaper;
  double velocity_samples = 0.2;  ///< tracking: q_v = (velocity_samples Ts)^2
  ObserverSettings observer{false};
  /// The controller's drive model (config key drive_model), what it assumes of its own drives
  /// at the joints; zero: none. Friction below.
  double viscous_friction = 0.0;  ///< b [N m s/rad]
  double coulomb_friction = 0.0;  ///< c [N m]
  double coulomb_velocity = 0.0;  ///< v_eps [rad/s] of c tanh(v / v_eps)
  bool models_friction() const { return viscous_friction > 0.0 || coulomb_friction > 0.0; }
  /// The controller's drive model: the gears' torsional stiffness k at the joint [N m/rad]
  /// (0: rigid gears). With k > 0 the drive angles are corrected for the gears' static twist,
  /// q1 = q1_encoder - tau(k-1) / k (the encoders read the motor side), above.
  double gear_stiffness = 0.0;
  double fd_step = 1e-6;             ///< step of the central-difference check (tests only)
  double estimate_tolerance = 1e-3;  ///< FK residual bound [m]
};

enum class ControllerStatus {
  kOk,
  kPseudoInverse,    ///< solved, with the pseudo-inverse (lambda = 0)
  kEstimateFailed,   ///< the drive measurements did not give a pose
  kLinearizeFailed,  ///< the estimate is unreachable or singular for the model
  kSolverFailed,     ///< non-finite problem or factorisation failure
  kBadInput,         ///< wrong size or non-finite measurement or window
  /// Set by the loop, not by step(): the following-error supervision faulted the run
  /// (control/following_error.hpp); u is zero from then on (the safe state).
  kFollowingError,
  /// Set by the loop: an encoder stopped counting while the drive moved
  /// (control/frozen_encoder.hpp); the safe state from then on.
  kEncoderFrozen,
};
/// The largest value a ControllerStatus takes (the check of a status read off the wire).
inline constexpr ControllerStatus kLastControllerStatus = ControllerStatus::kEncoderFrozen;

const char* to_string(ControllerStatus status);
inline bool usable(ControllerStatus s) {
  return s == ControllerStatus::kOk || s == ControllerStatus::kPseudoInverse;
}

struct ControllerOutput {
  InputVector u;           ///< u(k): FM [N, N, N m] (two-step) or drive torques [N m] (direct)
  PoseVector pose;         ///< x^ [m, m, rad]
  PoseVector velocity;     ///< x^' [m/s, m/s, rad/s]
  PoseVector disturbance;  ///< d_p [N, N, N m]: the force predicted for the sample (0: no observer)
  double sqrt_J = 0.0;     ///< |c_z| of (16), or sqrt of (9) for the classical law
  ControllerStatus status = ControllerStatus::kOk;
};

class PathController {
 public:
  void configure(const RobotModel& model, const ControllerSettings& settings, double Ts);
  /// The pose the robot starts at (estimator seed) and u(k-1) = 0.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& x0);
  ControllerStatus step(const Eigen::Ref<const Eigen::VectorXd>& q1,
                        const Eigen::Ref<const Eigen::VectorXd>& dq1,
                        const Eigen::Ref<const Eigen::VectorXd>& w,
                        const Eigen::Ref<const Eigen::VectorXd>& wv,
                        ControllerOutput& out) noexcept;

  int input_size() const { return linearizer_.input_size(); }
  int horizon() const { return settings_.law.horizon; }
  const ControllerSettings& settings() const { return settings_; }
  /// The drives' motion over the coming sample the model predicts, R_q1 (x^(k+1) - x^(k)) with
  /// x^(k+1) from (6) and u(k) (m) [rad]; after a usable step(). No heap allocation.
  void predicted_drive_step(Eigen::Ref<Eigen::VectorXd> out) const noexcept;
  /// R^T T at the last estimate (what the allocator needs in the two-step design).
  const ActuationMatrix& actuation() const { return linearizer_.terms().RtT; }
  /// (6) at the last estimate, as linearised (without the disturbance estimate).
  const DiscreteModel& discrete_model() const { return discrete_; }
  /// (6) the prediction used: d shifted by B_F d_p, and B by B_F D G with the force trend (equal
  /// to discrete_model() without observer).
  const DiscreteModel& predicted_model() const { return predicted_; }
  const DisturbanceObserver& observer() const { return observer_; }
  const Prediction& prediction() const { return prediction_; }
  /// u(k-1) as the last step() used it (the smoothing term's d0), for re-solving its problem.
  const InputVector& input_before_step() const { return u_before_; }

 private:
  void disturbance_input_matrix() noexcept;  ///< B_F_ at the last linearisation
  /// alpha u(k) into u_produced_ (and its drive torques into saturated_, two-step design).
  void produced_input(const InputVector& u) noexcept;
  /// predicted_.B += B_F D G (observer.force_trend).
  void force_gain_input() noexcept;
  /// A drive's planned velocity within kSteepFrictionWidths v_eps of rest in the coming sample
  /// (the force trend's hold; false without a drive model's Coulomb friction).
  bool friction_is_steep() const noexcept;
  /// a(k) - a(k-1) of the plan into acceleration_change_ (observer.acceleration_trend).
  void planned_acceleration_change(const Eigen::Ref<const Eigen::VectorXd>& wv) noexcept;
  /// v(k+1) = R_q1(w(k+1)) w'(k+1) into drive_velocity_next_, v(k) and v(k-1) moved on (drive
  /// friction).
  void planned_drive_velocity(const Eigen::Ref<const Eigen::VectorXd>& w,
                              const Eigen::Ref<const Eigen::VectorXd>& wv) noexcept;
  /// The encoders' reading at the joints, q1_joint_ and dq1_joint_ (gear twist).
  void read_joint_side(const Eigen::Ref<const Eigen::VectorXd>& q1,
                       const Eigen::Ref<const Eigen::VectorXd>& dq1) noexcept;
  /// FM_f(k) - FM_f(k-1) into friction_change_ and the first moment's increment into
  /// known_step_ (drive friction), after linearize() and disturbance_input_matrix().
  void friction_change() noexcept;
  /// The targets w, w' less the free response of known_step_ into w_known_, wv_known_.
  void known_step_targets(const Eigen::Ref<const Eigen::VectorXd>& w,
                          const Eigen::Ref<const Eigen::VectorXd>& wv) noexcept;

  const RobotModel* model_ = nullptr;
  ControllerSettings settings_;
  StateEstimator estimator_;
  Linearizer linearizer_;
  DiscreteModel discrete_;
  DiscreteModel predicted_;
  DisturbanceObserver observer_;
  DriveAllocator saturation_;  ///< the torque limits alone: alpha of u(k) for the observer
  AllocationResult saturated_;
  DriveVector no_preference_;  ///< zero: the minimum-norm preference of saturation_
  InputVector u_produced_;     ///< alpha u(k)
  DriveVector held_torque_;    ///< tau(k-1) [N m] at the joints (gear_stiffness)
  DriveVector q1_joint_;       ///< q1_encoder(k) less the twist [rad]
  DriveVector dq1_joint_;      ///< q1'_encoder(k) less the twist's rate [rad/s]
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxState, kMaxDof> B_F_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxInput, kMaxDof> pinv_RtT_;
  Prediction prediction_;
  PredictiveLaw law_;
  StateVector X_;
  InputVector u_prev_;
  InputVector u_before_;
  Eigen::VectorXd u_all_;
  double Ts_ = 0.0;
  PoseVector planned_velocity_;      ///< v_ref(k) [m/s, m/s, rad/s]
  PoseVector planned_acceleration_;  ///< a(k-1) [m/s^2, m/s^2, rad/s^2]
  PoseVector acceleration_change_;   ///< a(k) - a(k-1)
  // Drive friction.
  DriveFriction friction_;
  /// The plan's drive velocities v(k-1), v(k), v(k+1) [rad/s].
  DriveVector drive_velocity_before_, drive_velocity_, drive_velocity_next_;
  CoordinateVector plan_coordinates_;   ///< s at w(k+1)
  NullSpaceBasis plan_basis_;           ///< R at w(k+1)
  DriveVector friction_mean_;           ///< tau_f over the coming sample, its mean [N m]
  DriveVector friction_moment_;         ///< and its first moment [N m]
  PoseVector friction_force_;           ///< FM_f of the coming sample [N, N, N m]
  PoseVector friction_change_;          ///< FM_f(k) - FM_f(k-1)
  PoseVector moment_force_;             ///< G [N, N, N m]
  StateVector known_step_;              ///< e = [Ts B_F,v G; 0] (zero without friction)
  PoseVector applied_force_;            ///< F(k) = G alpha u(k) [N, N, N m] (force trend)
  ActuationMatrix force_gain_;          ///< D R^T T (force trend, direct design)
  StateVector free_, free_next_;        ///< A^j e
  Eigen::VectorXd w_known_, wv_known_;  ///< w, w' less the free response of e
};

}  // namespace pgpc
