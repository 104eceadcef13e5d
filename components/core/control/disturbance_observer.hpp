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
// would feed that noise back at the gain M / Ts. With velocity_gain L < 1 the observer also
// filters the velocity (a fixed-gain filter of the velocity rows, a steady-state Kalman
// filter's form):
//   x'^(k) = x'_pred(k) + L (x'_meas(k) - x'_pred(k)),
// x'_pred the velocity rows of the prediction above; the pose is taken as measured. The fit
// then sees L e_v: d^ follows a velocity disturbance by L a sample. The trade-off, measured on
// the laboratory robot (default path): with backlash and antibacklash, L = 1 lets the noise
// carry the drives across the play (442 um, limits hit); L = 0.5 tracks at 65 um against a
// 61 um estimate error. But L = 0.5 costs the unfiltered runs: a model error 21 um (7.8 um at
// L = 1), the drives plant without backlash 25 um (21 um). Hence the default 1.
//
// Ports: in X^(k), the model and input of sample k-1; out d^ [N, N, N m] (n), the filtered X^.
// configure() allocates; update() is noexcept and allocates nothing.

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
};

class DisturbanceObserver {
 public:
  void configure(int dof, const ObserverSettings& settings);
  void reset() noexcept;

  /// The model of the sample that ended: A, B, c of (6) and B_F at X^(k-1), the input u(k-1)
  /// applied over it, and X^(k-1). Call after each control step; the next update() uses it.
  void remember(const DiscreteModel& model, const Eigen::Ref<const Eigen::MatrixXd>& B_F,
                const Eigen::Ref<const Eigen::VectorXd>& X,
                const Eigen::Ref<const Eigen::VectorXd>& u) noexcept;
  /// The new measurement X^(k): corrects d^ and filters its velocity rows into state()
  /// (neither before the first remember(): state() is X^ then). False when the innovation was
  /// not finite (d^ kept, state() is X^).
  bool update(const Eigen::Ref<const Eigen::VectorXd>& X) noexcept;
  /// The last sample had no usable model (a failed step): the next update() does not correct
  /// d^ (it has no prediction to compare with); d^ is kept.
  void forget() noexcept { have_model_ = false; }

  bool enabled() const { return s_.enabled; }
  /// d^ [N, N, N m]: the generalized force the model lacks, as the plant showed it.
  const PoseVector& disturbance() const { return d_; }
  /// The last innovation e(k) (2n) [m, m, rad, m/s, m/s, rad/s], for diagnostics.
  const StateVector& innovation() const { return innovation_; }
  /// X^(k) of the last update() with the velocity filtered (velocity_gain) [m, m, rad, m/s,
  /// m/s, rad/s].
  const StateVector& state() const { return state_; }

 private:
  ObserverSettings s_;
  int n_ = 0;
  bool have_model_ = false;
  StateMatrix A_;
  StateInputMatrix B_;
  StateVector c_, X_prev_, innovation_, weighted_, state_;
  InputVector u_prev_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxState, kMaxDof> B_F_, fit_;
  Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxState, kMaxDof>>
      qr_;
  PoseVector d_, delta_;
};

}  // namespace pgpc
