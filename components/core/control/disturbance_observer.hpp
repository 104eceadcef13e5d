#pragma once
// Offset-free action: an estimate of the generalized force the model lacks (friction, the
// drives' rotor inertia, a heavier link, an unknown payload), for the prediction's free
// response f. The model of it is the augmented state [X; d] with d constant over a sample:
//   X(k+1) = A X(k) + B u(k) + c + B_F d(k),     d(k+1) = d(k),
// B_F the exact ZOH input matrix of a generalized force FM ([N, N, N m]; in the two-step design
// B_F = B, in the direct one B = B_F R^T T, so B_F = B (R^T T)^+). The state X is measured (the
// pose and velocity the estimator gets from the encoders), so the observer corrects d alone:
// the innovation of the last sample,
//   e(k) = X^(k) - (A X^(k-1) + B u(k-1) + c + B_F d^(k-1)),
// is explained by the force increment that fits it best in the weighted least-squares sense,
//   delta = argmin | V (B_F delta - e) |,   V = diag(I, velocity_weight I),
// and d^(k) = d^(k-1) + gain delta (gain 1: the disturbance of the last sample, deadbeat;
// smaller: a low-pass estimate). The controller adds B_F d^ to every stage of the prediction
// (a known offset: the square-root law solves the same stacked system with a shifted f).
//
// The measured velocity is noisy (the encoders' velocity channel: 1e-3 rad/s at the joint on
// the with_drives plant, against 2e-6 rad on the angle), and the tracking law and the fit above
// would feed that noise back at the gain M / Ts. Two ways to filter it:
//
// velocity_gain L < 1 (a fixed-gain filter of the velocity rows):
//   x'^(k) = x'_pred(k) + L (x'_meas(k) - x'_pred(k)),
// x'_pred the velocity rows of the prediction above; the pose is taken as measured. The fit
// then sees L e_v: d^ follows a velocity disturbance by L a sample. Measured on the laboratory
// robot: L = 0.5 keeps the drives with backlash off the play, but costs the unfiltered runs (a
// model error 21 um against 7.8 um at L = 1). Hence the default 1.
//
// A declared sensor noise (the Kalman form; kalman() true): a steady-state Kalman filter of the
// velocity and the disturbance, whose gain comes from the noise the controller's config
// declares at the drives (the joints): sigma_v [rad/s], the encoders' velocity reading, and
// sigma_a [rad/s^2], the change of the disturbance's acceleration per sample (process noise).
// Per DOF the model is a velocity driven by the disturbance's acceleration a = M^-1 d, a random
// walk:
//   [v; a](k+1) = [1 Ts; 0 1] [v; a](k) + [0; w],  y = v + n,  var(n) = sigma_v^2,
//   var(w) = sigma_a^2.
// The velocity estimate is least squares through R_q1 ((4)); with both covariances mapped by the
// same (R_q1^T R_q1)^-1 the Riccati solution is P (x) (R_q1^T R_q1)^-1 and the gain is the
// scalar one K = [K_v; K_a] per DOF, independent of the pose: computed once, in configure(), by
// iterating the Riccati recursion to its fixed point. In the step, with e(k) as above,
//   x'^(k) = x'_pred(k) + K_v e_v(k),   delta_a = K_a e_v(k),
// and d^ += delta, delta = argmin |V (B_F delta - [Ts^2/2 delta_a; Ts delta_a])| (the force of
// that acceleration, the fit above). gain and velocity_gain are not used then.
// The pose is taken as measured, as in the forms above: the encoders read the motor, whose angle
// carries the gear's twist tau / k, a pose that answers the torque within the sample. A filter
// that also weighs the pose innovation (the 3-state [p; v; a] with the encoders' angle noise,
// tried) feeds that twist back through a gain of 1 / Ts^2: on the with_drives plant it hit the
// torque limits in 70 % of the samples, even with exact encoders.
// Measured on the laboratory robot (default path with a 3 s dwell; ringing_test.cpp): with the
// gear play and antibacklash, sigma_v = 1e-3 rad/s and sigma_a = 0.05 rad/s^2 (K_v = 0.64) track
// at 63.0 um against a 60.8 um estimate error, no limit hit; sigma_a = 0.08 gives 74.7 um, 0.1
// lets the noise carry the drives across the play again (414 um, limits hit). Without the play
// the same 0.05 costs error (27.6 um against the deadbeat's 21.0 um, estimate errors 10 um).
//
// acceleration_trend (the force the model lacks moving with the planned acceleration): a model
// error in the inertia gives d = d0 - dM a, which the estimate above, the force of the sample
// that ended, follows a sample late. With the trend, the force predicted for the coming sample
// is
//   d_p(k) = d^(k) + Theta (a(k) - a(k-1)),
// a(k) the planned acceleration over sample k [m/s^2, m/s^2, rad/s^2] (the reference's), and
// Theta (n x n) the exponentially weighted least-squares fit of the estimate's changes to the
// planned acceleration's,
//   Theta = S_da (S_aa + eps I)^-1,  S_aa = beta S_aa + da da^T,  S_da = beta S_da + dd da^T,
// dd = d^(k+1) - d^(k), da = a(k) - a(k-1), beta = exp(-Ts / trend_memory). At rest (and on
// any constant planned acceleration) da = 0 and d_p = d^: the trend adds nothing there.
// Measured (links +20 %, a 0.5 kg payload the controller does not know): 2.58 um against
// 7.8 um without the trend (matched: 0.62 um); its largest error is in the first samples of the
// motion, before Theta is learned. It costs where the deadbeat estimate is itself too noisy: with
// the gear play and antibacklash (no declared noise, a case that hits the limits either way)
// 1.17 mm against 442 um; the Kalman form is the tuning there. Not with the Kalman form: its
// filtered d^ lags the plant's changes, and the fit reads the lag as a trend (406 um, with_drives
// without backlash).
//
// Known change (extrapolate's second argument): a force the controller models itself (the
// drive model's friction at the plan's velocity, path_controller.hpp) enters d_p as its change
// over the step, d_p = d^ + known change (+ the trend), and is kept out of the trend's fit. A
// known state increment (remember's last argument: the friction's first moment over the sample)
// is part of the prediction e(k) compares with, so d^ does not learn it.
//
// Tried for issue 10 and not kept (laboratory robot, default path with a 3 s dwell, lockstep;
// README's offset-free table):
// - The trend at every stage of the horizon (d at stage j from the plan's a(k+j), applied as a
//   shift of the targets by the extra force's free response): the model error 2.60 um against
//   2.58 um; the lambda = 1e-12 law's first move is set by its first stage.
// - The trend as an inertia correction of the model itself (F = d_c + Theta a with a the
//   sample's own acceleration, solved in (6): A, B, c corrected by Theta (Ts I - B_F,v
//   Theta)^-1), Theta fitted to the acceleration the plant showed: the start-up error goes
//   (2.05 um, the largest then at the start of the arc, 0.81 s, a direction the fit had not seen;
//   <= 1.21 um elsewhere), but that regressor carries the estimate's own errors: on the
//   with_drives plant the friction's jumps correlate the two, Theta grows toward M and the
//   corrected model toward singular (108 um, 385 um without the gear model). Fitted to the
//   model's commanded acceleration instead: 92 um on the model error (the fit feeds on its own
//   prediction); by instrumental variables (the shown acceleration, the plan's change as the
//   instrument, Theta = S_dz (S_xz + eps I)^-1): 311 um (S_xz, not symmetric, is near singular
//   in the directions the plan hardly excites).
// - Regressing on the commanded acceleration with the planned one as the extrapolation:
//   2.06 um at start-up, 4.05 um at 0.82 s (the two disagree where the plan turns).
// - A rest filter (while the plan rests, X^ = X_pred + g e and d^ += g delta, g = max(1/n,
//   g_min), the least-squares mean of a point at rest): the rest sign changes of the with_drives
//   encoders fall (922 -> 257 at g_min = 0.02, 98 at 0.005) but the robot drifts at rest (49.7,
//   59.1 um): the rigid model has no friction at rest (the drives' tanh law is a damper of
//   c / v_eps = 30 N m s/rad there), so the filtered state follows a prediction the robot does
//   not; with the drive model's friction declared too: 41.8 um, 264 changes.
// - A rest band (the plan's pose as the state while the estimate lies within a band of it):
//   the first sample out of the band is answered at full gain (torque kicks of 2.4 N m; 45 um
//   at a 3 um band, 101 um at 5 um); and more smoothing at rest (du weight 1e-8 .. 1e-5): the
//   rest sign changes fall (922 -> 493 at 1e-6) and go only at 1e-5, where the runs fault (a
//   frozen encoder at 1e-6 and 1e-5: the drives stop in their friction while the model
//   predicts motion; 866 um): the deadbeat d^ keeps answering the noise, the law no longer.
// - The drive model's friction (with_drives without backlash, exact encoders; path_controller.hpp
//   lists what is kept, 0.857 um): its mean over every stage's planned ramp (0.840 um) or its
//   first moment at every stage (1.07 um) instead of the first stage's alone; the ramp started
//   at the measured drive velocity (1.05-1.07 um: the friction's slope feeds the velocity error
//   back); the twist's rate with tau_f' at the measured velocity (0.913 um).
//
// Ports: in X^(k), the model and input of sample k-1, a(k) - a(k-1); out d^ and d_p [N, N, N m]
// (n), the filtered X^.
// configure() allocates; update() is noexcept and allocates nothing.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

#include "control/linear_model.hpp"

namespace pgpc {

struct ObserverSettings {
  bool enabled = true;
  double gain = 1.0;             ///< (0, 1]: the share of the last innovation taken per sample
  double velocity_weight = 1.0;  ///< V of the fit: velocity rows' weight [s], against positions
  double max_disturbance = 0.0;  ///< |d^_i| bound [N, N m] (0: none), against wind-up
  /// (0, 1]: L, the share of the measured velocity's deviation from the prediction taken
  /// (1: the measurement as it is).
  double velocity_gain = 1.0;
  /// The Kalman form (both > 0, or both 0: the forms above): sigma_v, the standard deviation of
  /// a velocity reading at the joint [rad/s]; sigma_a, of the change per sample of the
  /// disturbance's acceleration at the joint [rad/s^2].
  double velocity_noise = 0.0;
  double disturbance_noise = 0.0;
  bool kalman() const { return velocity_noise > 0.0; }
  bool acceleration_trend = false;  ///< d_p = d^ + Theta (a(k) - a(k-1)), above
  double trend_memory = 1.0;        ///< the fit's time constant [s]
  /// eps of the fit [m^2/s^4 and rad^2/s^4]: the weight of the prior Theta = 0, against the
  /// first few samples' pairs.
  double trend_regularisation = 1e-12;
};

/// The steady-state Kalman gain [K_v; K_a] of the per-DOF model above (K_v [-], K_a [1/s]);
/// throws when the Riccati recursion does not settle.
Eigen::Vector2d steady_state_gain(double Ts, double velocity_noise, double disturbance_noise);

class DisturbanceObserver {
 public:
  /// Ts: the sample period [s] (the Kalman form's model).
  void configure(int dof, const ObserverSettings& settings, double Ts);
  void reset() noexcept;

  /// The model of the sample that ended: A, B, c of (6) and B_F at X^(k-1), the input u(k-1)
  /// applied over it, and X^(k-1). Call after each control step; the next update() uses it.
  void remember(const DiscreteModel& model, const Eigen::Ref<const Eigen::MatrixXd>& B_F,
                const Eigen::Ref<const Eigen::VectorXd>& X,
                const Eigen::Ref<const Eigen::VectorXd>& u) noexcept;
  /// The same with known_step, a state increment over the sample the controller predicts
  /// itself beyond A X + B u + c + B_F d_p (2n) [m, m, rad, m/s, m/s, rad/s]: the drive model's
  /// friction moment (path_controller.hpp), kept out of d^.
  void remember(const DiscreteModel& model, const Eigen::Ref<const Eigen::MatrixXd>& B_F,
                const Eigen::Ref<const Eigen::VectorXd>& X,
                const Eigen::Ref<const Eigen::VectorXd>& u,
                const Eigen::Ref<const Eigen::VectorXd>& known_step) noexcept;
  /// The new measurement X^(k): corrects d^ and filters its velocity rows into state()
  /// (neither before the first remember(): state() is X^ then). False when the innovation was
  /// not finite (d^ kept, state() is X^).
  bool update(const Eigen::Ref<const Eigen::VectorXd>& X) noexcept;
  /// The last sample had no usable model (a failed step): the next update() does not correct
  /// d^ (it has no prediction to compare with); d^ is kept.
  void forget() noexcept { have_model_ = false; }

  /// The force for the prediction of the coming sample, d_p(k) [N, N, N m]; the change of the
  /// planned acceleration from the sample that ended to the coming one, a(k) - a(k-1) [m/s^2,
  /// m/s^2, rad/s^2] (zero without acceleration_trend: d_p = d^). Call after update(); the
  /// next update() compares the plant with the prediction made with d_p.
  const PoseVector& extrapolate(
      const Eigen::Ref<const Eigen::VectorXd>& acceleration_change) noexcept {
    return extrapolate(acceleration_change, PoseVector());
  }
  /// known_change: the change of a force the controller models itself over the same step (the
  /// drive model's friction at the plan's velocity) [N, N, N m], added to d_p and kept out of
  /// the trend's fit.
  const PoseVector& extrapolate(const Eigen::Ref<const Eigen::VectorXd>& acceleration_change,
                                const Eigen::Ref<const Eigen::VectorXd>& known_change) noexcept;

  bool enabled() const { return s_.enabled; }
  /// d^ [N, N, N m]: the generalized force the model lacks, as the plant showed it.
  const PoseVector& disturbance() const { return d_; }
  /// Theta of acceleration_trend [N s^2/m, N s^2/rad, N m s^2/m, ...] (zero without it).
  const PoseMatrix& trend() const { return theta_; }
  /// The last innovation e(k) (2n) [m, m, rad, m/s, m/s, rad/s], for diagnostics.
  const StateVector& innovation() const { return innovation_; }
  /// X^(k) of the last update(), filtered (velocity_gain, or the Kalman gain) [m, m, rad, m/s,
  /// m/s, rad/s].
  const StateVector& state() const { return state_; }
  /// K of the Kalman form (zero without it).
  const Eigen::Vector2d& kalman_gain() const { return K_; }

 private:
  bool kalman_update() noexcept;        ///< the Kalman form of update(), after e(k)
  bool correct_disturbance() noexcept;  ///< d^ += the fit of B_F delta to weighted_
  void fit_trend() noexcept;            ///< Theta from the last pair (acceleration_trend)

  ObserverSettings s_;
  int n_ = 0;
  double Ts_ = 0.0;
  Eigen::Vector2d K_ = Eigen::Vector2d::Zero();
  bool have_model_ = false;
  StateMatrix A_;
  StateInputMatrix B_;
  StateVector c_, X_prev_, innovation_, weighted_, state_;
  InputVector u_prev_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxState, kMaxDof> B_F_, fit_;
  Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxState, kMaxDof>>
      qr_;
  PoseVector d_, delta_, delta_a_;
  PoseVector d_used_, acceleration_change_, change_,
      known_change_;  ///< d_p, a(k) - a(k-1), d^(k+1) - d^(k)
  PoseMatrix theta_, S_aa_, S_da_, regularised_;
  Eigen::LLT<PoseMatrix> llt_;
  double beta_ = 0.0;
};

}  // namespace pgpc
