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
// 1.17 mm against 442 um (the force trend: 450 um); the Kalman form is the tuning there. Not
// with the Kalman form: its filtered d^ lags the plant's changes, and the fit reads the lag as a
// trend (406 um, with_drives without backlash).
//
// force_trend (the default's trend: the force the model lacks moving with the generalized force
// the drives apply): an inertia error seen from the force side. The plant's a = (M + dM)^-1 F
// is the model's a = M^-1 (F + d) with d = d0 + D F, D = -dM (M + dM)^-1; per coordinate (D
// diagonal, a mass-error gain each; the off-diagonal coupling of dM is small against the
// noise a full fit of it reads, measured below),
//   d(k) = d^(k) + D (F(k) - F(k-1)),
// F(k) the generalized force of the coming sample [N, N, N m] (the law's decision: the
// controller folds D into the prediction's B, B' = B + B_F D G, G = I in the two-step design and
// R^T T in the direct one, and the offset d^(k) - D F(k-1) into its free response), and D the
// exponentially weighted, regularised least-squares fit per coordinate of the estimate's
// changes to the applied force's,
//   D_ii = S_df,i / (S_ff,i + eps),
//   S_ff,i = beta S_ff,i + dF_i^2,  S_df,i = beta S_df,i + dd_i dF_i,
// dd = d^(k+1) - d^(k) less the known change (below), dF = F(k) - F(k-1), beta as above, eps
// (force_trend_regularisation) the weight of the prior D = 0, and |D_ii| <= kMaxForceGain = 0.25
// (a plant between 0.8 and 1.33 times the model's mass: B' stays far from singular, and the
// first pairs of a noisy start cannot swing it further). The regressor
// is the force the controller applied, known exactly, where the acceleration trend's is the
// plan's: the force the model lacks follows the plant's acceleration, which the law's
// corrections move off the plan (at the start from rest the law's first move is half the
// plan's, so a plan-based Theta is fitted 40 % short, and the corrections themselves meet the
// heavier plant unmodelled). The fit is held (neither forgetting nor adding a pair) for a
// sample the controller marks (apply_force's hold: where its drive model's friction is steep,
// path_controller.hpp), so that friction changes are not read as inertia.
// Measured (laboratory robot, default path with a 3 s dwell; README's offset-free table; the
// acceleration trend's figure in brackets): links +20 %, a 0.5 kg payload: 0.795 um (2.58 um;
// D_xx = -0.1667, the plant's -0.2 / 1.2), the matched run 0.611 um (0.619 um); with_drives
// without backlash, exact encoders, drive model: 0.645 um (0.857 um; 1.08 um without the hold);
// with its encoders 18.9 um (22.0 um), without the drive model 21.3 um (21.0 um). It costs
// where the deadbeat d^ is noisy and no drive model says more: over the encoders' seeds 1-4
// the drives without the drive model track at 21.3, 28.0, 21.8, 24.6 um (21.0, 25.2, 21.3,
// 24.0 um), with it at 18.9, 24.0, 18.8, 22.4 um (22.0, 26.2, 21.0, 21.0 um).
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
// - The force trend with a full D (the least-squares fit S_df (S_ff + eps I)^-1): at eps =
//   1e-12 N^2 a phi column of -1.25e4 from the first samples (the plan hardly moves phi), the
//   drives runs 177-339 um; at eps = 1e-2 the model error 0.795 um as the diagonal, but the
//   drives with their encoders 33.7 um (21.0 um; the noise's cross-terms), 0.813 um exact.
// - The force trend's eps (diagonal, the hold on, bound 0.5): 1e-4 N^2 0.704 um on the model
//   error but 0.699 um on the drives (exact encoders); 1e-3 0.712 / 0.673 um; 1e-2 (kept)
//   0.795 / 0.645 um; 1e-1 1.44 / 0.645 um; 1 3.12 / 0.649 um. The hold's width 2, 3 (kept),
//   5 v_eps: 0.645, 0.645, 0.643 um.
// - The force trend's bound 0.5 instead of 0.25: the same on the model error and the exact
//   drives, 21.0 um on the drives with their encoders without the drive model, but 39.1 um on
//   the encoders' seed 4 (the first two pairs of the start, noise, swing D to +0.5 and -0.5;
//   24.6 um at 0.25); one-sided, [-0.5, 0] (only a heavier plant): 32.6 um on seed 1.
// - The force trend's pairs taken only where the plan excites them (|a(k) - a(k-1)| per
//   coordinate >= 0.02, 0.05, 0.1 m/s^2): nothing gained (the start's first pair is the plan's
//   own; seed 4 38.6 um at each), the model error 1.86 um at 0.1.
//
// Ports: in X^(k), the model and input of sample k-1, a(k) - a(k-1) or F(k) (force_trend); out
// d^ and d_p [N, N, N m] (n), D, the filtered X^.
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
  bool force_trend = false;  ///< d = d^ + D (F(k) - F(k-1)), D diagonal, above
  /// eps of the force trend's fit [N^2 and N^2 m^2]: the weight of the prior D = 0.
  double force_trend_regularisation = 1e-2;
};

/// The bound of the force trend's |D_ii| (above).
inline constexpr double kMaxForceGain = 0.25;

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
  /// With force_trend d_p is the offset d^ + known change - D F(k-1); apply_force() adds D F(k).
  const PoseVector& extrapolate(const Eigen::Ref<const Eigen::VectorXd>& acceleration_change,
                                const Eigen::Ref<const Eigen::VectorXd>& known_change) noexcept;
  /// force_trend: the generalized force the drives produce over the coming sample, F(k) [N, N,
  /// N m], after the law; d_p becomes the whole force predicted for the sample, d^ + known
  /// change + D (F(k) - F(k-1)). hold: the next update() keeps D's fit as it is (this sample's
  /// pair is not fitted). Call after extrapolate() and before the next update().
  void apply_force(const Eigen::Ref<const Eigen::VectorXd>& force, bool hold) noexcept;
  bool force_trend() const { return s_.enabled && s_.force_trend; }
  /// d_p [N, N, N m], as extrapolate() or apply_force() left it.
  const PoseVector& predicted_force() const { return d_used_; }

  bool enabled() const { return s_.enabled; }
  /// d^ [N, N, N m]: the generalized force the model lacks, as the plant showed it.
  const PoseVector& disturbance() const { return d_; }
  /// Theta of acceleration_trend [N s^2/m, N s^2/rad, N m s^2/m, ...] (zero without it).
  const PoseMatrix& trend() const { return theta_; }
  /// D of force_trend [-], diagonal (zero without it).
  const PoseMatrix& force_gain() const { return force_gain_; }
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
  void fit_force_gain() noexcept;       ///< D from the last pair (force_trend)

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
  // force_trend: F(k-1), F(k) - F(k-1), the fit's sums S_ff, S_df (diagonal), D.
  PoseVector applied_force_, force_change_, S_ff_, S_df_;
  PoseMatrix force_gain_;
  bool hold_ = false;  ///< the last apply_force()'s hold
  double beta_ = 0.0;
};

}  // namespace pgpc
