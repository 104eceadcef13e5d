#pragma once
// Drive allocation (17): drive torques u from the generalized forces FM,
//   R^T T u = FM   (n equations, m >= n unknowns; rank-deficient for a redundant robot).
//
// Among all solutions it takes the one closest to a preferred torque u_pref in the weighted
// norm |u - u_pref|_W, W = diag(w) (w = 1: the minimum-norm pseudo-inverse solution when
// u_pref = 0), subject to
//   torque limits        -tau_max_i <= u_i <= tau_max_i                      (always)
//   antibacklash         sign_i u_i >= tau_min                                (optional)
// Antibacklash uses the null space of R^T T: a preload that every drive feels and the
// platform does not. With v = W^{1/2} u and K = R^T T W^{-1/2} = Q1 R1^T (QR of K^T):
//   v = v_p + N z,  v_p = Q1 R1^{-T} FM (minimum norm),  N = Q2 (orthonormal null space),
// so the problem is the projection of z0 = N^T (W^{1/2} u_pref) onto a polytope: a small QP
// (small_qp.hpp). For one redundant drive the polytope is an interval of the preload z and
// the QP's answer is its closed form (a test checks that).
//
// Priorities, highest first: the torque limits (never broken), FM exact, the antibacklash
// margins while they can all hold, the preload's rate bound, the preference.
//   - Rate bound (antibacklash only; max_preload_step > 0, default 2 tau_min): the preload
//     p = v - v_p changes by at most max_preload_step per drive and sample,
//     |p_i - p_prev,i| <= d_i (2 m more rows of the QP). It gives way to the margins where they
//     need a faster preload, and to the limits; where the margins cannot all hold it is kept,
//     so that a margin is given up (and regained) as a ramp, not a step.
//     With rate_before_margins it does not give way to the margins either: the largest smallest
//     margin under the rate bound is taken (kSignInfeasible), so that no drive's torque changes
//     by more than max_preload_step plus the change of the minimum-norm part.
//   - Graceful antibacklash: when not every margin sign_i u_i >= tau_min can hold, the
//     allocation maximises the smallest margin, t* = max t subject to sign_i u_i >= t for every
//     drive (t* < tau_min, found by bisection on the QP's feasibility; t* may be negative:
//     then the drives at it change sign, by as little as the geometry allows), and takes the
//     admissible solution nearest the preference at that margin. It is continuous where the
//     margins become infeasible: no preload is dropped at once (kSignInfeasible, FM exact;
//     lost_sign names the drives below tau_min).
//   - If FM itself is beyond the limits, the largest alpha FM (0 <= alpha < 1) that the limits
//     allow is produced (kLimitHit).
// Preference (two-step design): zero, the minimum-norm preload; or, with prefer_previous, the
// last torques relaxed toward the minimum-norm preload with the time constant
// preload_relaxation (u_pref = (1 - Ts / T) u_prev), so that a preload a past sample needed
// does not stay on (wind up) once the margins no longer need it.

#include <cstdint>

#include <Eigen/Core>

#include "control/small_qp.hpp"
#include "robot/robot_model.hpp"

namespace pgpc {

struct AllocationSettings {
  bool weighted = false;    ///< false: minimum norm, W = I
  Eigen::VectorXd weights;  ///< w_i > 0 (weighted only)
  bool antibacklash = false;
  Eigen::VectorXd signs;  ///< +1 / -1 per drive (antibacklash only)
  double tau_min = 0.0;   ///< antibacklash margin [N m]
  /// Antibacklash: the preload's change per sample and drive [N m]; 0: unbounded.
  double max_preload_step = 0.0;
  /// Antibacklash: the rate bound ranks above the margins: where the margins need a faster
  /// preload than max_preload_step, the largest smallest margin under the rate bound is taken
  /// (kSignInfeasible) instead of a step of the preload.
  bool rate_before_margins = false;
  bool prefer_previous = false;  ///< two-step: u_pref = last torques (smooth preload), not 0
  /// prefer_previous: the time constant [s] of the relaxation toward the minimum-norm preload.
  double preload_relaxation = 0.1;
};

enum class AllocationStatus {
  kOk,
  kSignInfeasible,  ///< no same-sign solution within the limits; FM exact, some sign lost
  kLimitHit,        ///< FM needs more than the torque limits; FM scaled down by alpha
  kSingular,        ///< R^T T lost rank; zero torque
  kNonFinite,       ///< FM or R^T T not finite; zero torque
  /// No usable control this sample (AllocationStage::step with an unusable controller status):
  /// zero torque, the safe state from here on. Its value is the wire's (idl/drive_command.idl
  /// kAllocationSkipped, asserted in drive_allocator.cpp, which writes it).
  kSkipped = 255,
};

const char* to_string(AllocationStatus status);

struct AllocationResult {
  DriveVector torque;  ///< u [N m] at the joints
  AllocationStatus status = AllocationStatus::kOk;
  double fm_scale = 1.0;     ///< alpha: the fraction of FM produced
  double fm_residual = 0.0;  ///< |R^T T u - FM|
  /// Antibacklash: bit i set when drive i ended below its margin, sign_i u_i < tau_min
  /// (kSignInfeasible); 0 otherwise.
  std::uint32_t lost_sign = 0;
  /// Antibacklash: the smallest margin min_i sign_i u_i [N m] (>= tau_min when kOk).
  double min_margin = 0.0;
};

class DriveAllocator {
 public:
  /// Validates sizes, signs and margins against the robot; throws std::invalid_argument.
  /// Ts: the sample period [s] (the preload relaxation's step).
  void configure(const RobotModel& model, const AllocationSettings& settings, double Ts);

  /// u for FM given R^T T at the current pose, nearest u_pref (zero: the minimum-norm
  /// solution; the last torques: a smooth preload; the controller's torques in the direct
  /// design). No heap allocation.
  AllocationStatus allocate(const Eigen::Ref<const Eigen::MatrixXd>& RtT,
                            const Eigen::Ref<const Eigen::VectorXd>& FM,
                            const Eigen::Ref<const Eigen::VectorXd>& u_pref,
                            AllocationResult& out) noexcept;

  const AllocationSettings& settings() const { return s_; }
  const DriveVector& torque_limits() const { return tau_max_; }

  /// The preference of the two-step design for the next sample, from the torques just
  /// allocated: zero, or (prefer_previous) u_prev relaxed toward the minimum-norm preload.
  double preference_factor() const { return preference_factor_; }

 private:
  /// Solves with the given bounds on u (and the rate bound on the preload when `rate`); false
  /// when infeasible.
  bool solve(const Eigen::Ref<const Eigen::VectorXd>& FM, const DriveVector& lower,
             const DriveVector& upper, const Eigen::Ref<const Eigen::VectorXd>& u_pref, bool rate,
             DriveVector& u) noexcept;
  /// The margin bounds sign_i u_i >= margin (within the limits) into lower/upper.
  void margin_bounds(double margin, DriveVector& lower, DriveVector& upper) const noexcept;
  /// The kOk or kSignInfeasible allocation; false when the limits cannot carry FM.
  bool allocate_within_limits(const Eigen::Ref<const Eigen::VectorXd>& FM,
                              const Eigen::Ref<const Eigen::VectorXd>& u_pref,
                              AllocationResult& out, DriveVector& u) noexcept;
  /// From an admissible u: the admissible u of the largest smallest margin (bisection).
  void largest_margin(const Eigen::Ref<const Eigen::VectorXd>& FM,
                      const Eigen::Ref<const Eigen::VectorXd>& u_pref, bool rate,
                      DriveVector& u) noexcept;
  bool factorize(const Eigen::Ref<const Eigen::MatrixXd>& RtT) noexcept;

  AllocationSettings s_;
  int n_ = 0;
  int m_ = 0;
  DriveVector sqrt_w_;
  DriveVector tau_max_;
  DriveVector lower_sign_;
  DriveVector upper_sign_;
  DriveVector lower_limit_;
  DriveVector upper_limit_;
  DriveVector lower_trial_, upper_trial_;
  double preference_factor_ = 0.0;
  // The preload of the last allocation (whitened, v - v_p) and whether there is one.
  DriveVector preload_;
  bool has_preload_ = false;
  DriveVector particular_;  // v_p of the current sample
  // Factorisation of K^T = (R^T T W^{-1/2})^T, m x n.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArms, kMaxArms> Q_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof> R1_;
};

}  // namespace pgpc
