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
// When no admissible solution exists the status says which constraint made it so, and the
// torques are the best admissible ones: limits are never broken; antibacklash is given up
// first (kSignInfeasible, FM still exact); if FM itself is beyond the limits, the largest
// alpha FM (0 <= alpha < 1) that the limits allow is produced (kLimitHit).

#include <Eigen/Core>

#include "control/small_qp.hpp"
#include "robot/robot_model.hpp"

namespace pgpc {

struct AllocationSettings {
  bool weighted = false;             ///< false: minimum norm, W = I
  Eigen::VectorXd weights;           ///< w_i > 0 (weighted only)
  bool antibacklash = false;
  Eigen::VectorXd signs;             ///< +1 / -1 per drive (antibacklash only)
  double tau_min = 0.0;              ///< antibacklash margin [N m]
  bool prefer_previous = false;      ///< two-step: u_pref = last torques (smooth preload), not 0
};

enum class AllocationStatus {
  kOk,
  kSignInfeasible,  ///< no same-sign solution within the limits; FM exact, some sign lost
  kLimitHit,        ///< FM needs more than the torque limits; FM scaled down by alpha
  kSingular,        ///< R^T T lost rank; zero torque
  kNonFinite,       ///< FM or R^T T not finite; zero torque
};

const char* to_string(AllocationStatus status);

struct AllocationResult {
  DriveVector torque;            ///< u [N m] at the joints
  AllocationStatus status = AllocationStatus::kOk;
  double fm_scale = 1.0;         ///< alpha: the fraction of FM produced
  double fm_residual = 0.0;      ///< |R^T T u - FM|
};

class DriveAllocator {
 public:
  /// Validates sizes, signs and margins against the robot; throws std::invalid_argument.
  void configure(const RobotModel& model, const AllocationSettings& settings);

  /// u for FM given R^T T at the current pose, nearest u_pref (zero: the minimum-norm
  /// solution; the last torques: a smooth preload; the controller's torques in the direct
  /// design). No heap allocation.
  AllocationStatus allocate(const Eigen::Ref<const Eigen::MatrixXd>& RtT,
                            const Eigen::Ref<const Eigen::VectorXd>& FM,
                            const Eigen::Ref<const Eigen::VectorXd>& u_pref,
                            AllocationResult& out) noexcept;

  const AllocationSettings& settings() const { return s_; }
  const DriveVector& torque_limits() const { return tau_max_; }

 private:
  /// Solves with the given bounds on u; false when infeasible.
  bool solve(const Eigen::Ref<const Eigen::VectorXd>& FM, const DriveVector& lower,
             const DriveVector& upper, const Eigen::Ref<const Eigen::VectorXd>& u_pref,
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
  // Factorisation of K^T = (R^T T W^{-1/2})^T, m x n.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArms, kMaxArms> Q_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof> R1_;
};

}  // namespace pgpc
