#pragma once
// Immutable robot model (Pinocchio's Model/Data split: the model is built once from a validated
// RobotDescription; every per-sample computation writes into caller-owned, fixed-capacity
// Eigen objects, so nothing here allocates on the heap).
//
// Physical coordinates (paper, section 2):  s = [x (n), q1 (m), q2 (m)], n = DOF, m = arms.
// Geometric constraints, two per arm i:
//   f_i(s) = p_WA_i + l1_i e(q1_i) + l2_i e(q2_i) - p_WC_i(x) = 0,   e(a) = [cos a, sin a]
// The DAE (1):        M(s) s'' - Phi_s^T mu = g(s, s') + T u,   f(s) = 0
//   (mu: Lagrange multipliers; the paper writes lambda, which here names the GPC penalty.)
// Null-space basis (3): R = [I; R_q1; R_q2], R_q = -Phi_q^{-1} Phi_x, so Phi_s R = 0, s' = R x'.
// Reduced ODE (2):    R^T M R x'' + R^T M R' x' = R^T g + R^T T u,  with R^T T = R_q1^T;
// its exact derivatives in x and x' (for the linearisation): reduced_acceleration_derivatives().

#include <array>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "robot/robot_description.hpp"

namespace pgpc {

inline constexpr int kMaxCoordinates = kMaxDof + 2 * kMaxArms;
inline constexpr int kMaxConstraints = 2 * kMaxArms;

// Fixed-capacity dynamic types: sized at run time, stored inline, never on the heap.
using PoseVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using DriveVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxArms, 1>;
using CoordinateVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCoordinates, 1>;
using ConstraintVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxConstraints, 1>;
using PoseMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;
/// R (coordinates x DOF), also used for its rate R'.
using NullSpaceBasis =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCoordinates, kMaxDof>;
/// R_q1 (arms x DOF): q1' = R_q1 x' (4); its transpose is R^T T.
using DriveJacobian = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArms, kMaxDof>;
using ActuationMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxArms>;
using MassMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCoordinates, kMaxCoordinates>;
using ConstraintJacobian =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxConstraints, kMaxCoordinates>;
using InputMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCoordinates, kMaxArms>;

/// Arm i's share of the DAE (1) at one state. (1) is block structured for every robot of this
/// family: no link touches the platform's coordinates and no two arms share one, so
///   M = diag(M_x, M_1, ..., M_m),  M_x = diag(m_P, m_P, I_P) (n x n), M_i 2x2 in (q1_i, q2_i),
/// and f_i depends on x and (q1_i, q2_i) alone, so
///   Phi_s = [Phi_x | Phi_q],  Phi_q = diag(Phi_q,1, ..., Phi_q,m) (2x2 blocks),
/// with rows 2i, 2i+1 of f and columns q1_index(i), q2_index(i) of s for arm i.
struct ArmTerms {
  Eigen::Matrix2d M;                        ///< M(s) in (q1_i, q2_i) [kg m^2]
  Eigen::Vector2d g;                        ///< g(s, s') in (q1_i, q2_i) [N m]
  Eigen::Vector2d f;                        ///< f_i(s) [m]
  Eigen::Matrix<double, 2, kMaxDof> Phi_x;  ///< df_i/dx; the columns from dof() on are zero
  Eigen::Matrix2d Phi_q;         ///< df_i/d(q1_i, q2_i) = [l1 e'(q1_i), l2 e'(q2_i)] [m/rad]
  Eigen::Vector2d rate_product;  ///< rows 2i, 2i+1 of (d/dt Phi_s) s' [m/s^2]
};

/// The terms of (1) in their block structure (see ArmTerms); the entries from dof() (arm_count())
/// on are unused.
struct BlockTerms {
  Eigen::Matrix<double, kMaxDof, 1> M_x;  ///< diagonal of the platform block [kg, kg, kg m^2]
  Eigen::Matrix<double, kMaxDof, 1> g_x;  ///< g(s, s') in x: the platform's weight [N, N, N m]
  std::array<ArmTerms, kMaxArms> arms;
};

/// Distances to the two singularities that matter (both 1 far away, 0 at the singularity).
struct SingularityMeasure {
  /// min_i |sin(q2_i - q1_i)|: 0 when a leg is stretched or folded and Phi_q loses rank.
  double leg = 0.0;
  /// Inverse condition number of R_q1 diag(L, L, 1): 0 when R^T T loses rank and the drives
  /// lose control of a direction of the platform.
  double actuation = 0.0;
};

/// Every term of the reduced ODE (2) at one state, kept together so that callers (the
/// linearisation, the plant's energy check, the allocator) can read what they need.
struct ReducedTerms {
  CoordinateVector s;   ///< [x, q1(x), q2(x)]
  CoordinateVector ds;  ///< R x'
  NullSpaceBasis R;     ///< (3)
  NullSpaceBasis dR;    ///< dR/dt
  MassMatrix M;         ///< M(s)
  CoordinateVector g;   ///< g(s, s') of (1)
  PoseMatrix Mr;        ///< R^T M R
  PoseVector h;         ///< R^T M R' x'
  PoseVector Rg;        ///< R^T g
  ActuationMatrix RtT;  ///< R^T T = R_q1^T (n x m)
  Eigen::LLT<PoseMatrix> Mr_llt;
};

class RobotModel {
 public:
  /// Takes a description that already passed config validation; re-checks the invariants the
  /// maths relies on and throws std::invalid_argument naming the field if one is broken.
  explicit RobotModel(RobotDescription description);

  const RobotDescription& description() const { return d_; }
  int dof() const { return n_; }
  int arm_count() const { return m_; }
  int coordinate_count() const { return n_ + 2 * m_; }
  int q1_index(int arm) const { return n_ + arm; }
  int q2_index(int arm) const { return n_ + m_ + arm; }

  /// p_WC_i(x): attachment point of arm i in W.
  Eigen::Vector2d attachment_point(const Eigen::Ref<const Eigen::VectorXd>& x, int arm) const;
  /// p_WB_i(q1_i): elbow of arm i in W.
  Eigen::Vector2d elbow_point(double q1, int arm) const;

  /// Inverse kinematics q1(x), q2(x) on each arm's configured elbow branch.
  /// Returns false (outputs unspecified) when a leg cannot reach its attachment point.
  bool inverse_kinematics(const Eigen::Ref<const Eigen::VectorXd>& x,
                          Eigen::Ref<Eigen::VectorXd> q1,
                          Eigen::Ref<Eigen::VectorXd> q2) const noexcept;
  /// s = [x, q1(x), q2(x)]; false when unreachable.
  bool physical_coordinates(const Eigen::Ref<const Eigen::VectorXd>& x,
                            Eigen::Ref<Eigen::VectorXd> s) const noexcept;

  /// Forward kinematics from the measured drive angles: x minimising
  /// sum_i (|p_WC_i(x) - p_WB_i(q1_i)| - l2_i)^2 by Gauss-Newton from x (in/out).
  /// Redundant drives make this a least-squares fit. Returns the residual norm [m] (NaN when
  /// it did not converge in max_iterations).
  double forward_kinematics(const Eigen::Ref<const Eigen::VectorXd>& q1,
                            Eigen::Ref<Eigen::VectorXd> x, int max_iterations = 20) const noexcept;

  /// f(s) (2m).
  void constraints(const Eigen::Ref<const Eigen::VectorXd>& s,
                   Eigen::Ref<Eigen::VectorXd> f) const noexcept;
  /// Phi_s = df/ds (2m x (n+2m)).
  void constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& s,
                           Eigen::Ref<Eigen::MatrixXd> Phi_s) const noexcept;
  /// (d/dt Phi_s) s' (2m): the velocity-product term of the acceleration constraint
  /// Phi_s s'' + (d/dt Phi_s) s' = 0.
  void constraint_rate_product(const Eigen::Ref<const Eigen::VectorXd>& s,
                               const Eigen::Ref<const Eigen::VectorXd>& ds,
                               Eigen::Ref<Eigen::VectorXd> out) const noexcept;
  /// M(s) of (1), rigid links only (drive rotors are the plant's business).
  void mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& s,
                   Eigen::Ref<Eigen::MatrixXd> M) const noexcept;
  /// g(s, s') of (1): gravity minus the centrifugal terms of the distal links.
  void right_side(const Eigen::Ref<const Eigen::VectorXd>& s,
                  const Eigen::Ref<const Eigen::VectorXd>& ds,
                  Eigen::Ref<Eigen::VectorXd> g) const noexcept;
  /// Every term of (1) above in its block structure: the numbers of mass_matrix(), right_side(),
  /// constraints(), constraint_jacobian() and constraint_rate_product() to rounding, without the
  /// zeros and with one sine and cosine per angle.
  void block_terms(const Eigen::Ref<const Eigen::VectorXd>& s,
                   const Eigen::Ref<const Eigen::VectorXd>& ds, BlockTerms& out) const noexcept;
  /// Only f and its Jacobian (ArmTerms::f, Phi_x, Phi_q); the other members of out are kept.
  void constraint_blocks(const Eigen::Ref<const Eigen::VectorXd>& s,
                         BlockTerms& out) const noexcept;
  /// T of (1): maps the m drive torques onto the q1 coordinates.
  const InputMatrix& input_matrix() const { return T_; }

  double kinetic_energy(const Eigen::Ref<const Eigen::VectorXd>& s,
                        const Eigen::Ref<const Eigen::VectorXd>& ds) const noexcept;
  double potential_energy(const Eigen::Ref<const Eigen::VectorXd>& s) const noexcept;

  /// R of (3) at s; false when Phi_q is singular (a leg stretched or folded).
  bool null_space_basis(const Eigen::Ref<const Eigen::VectorXd>& s,
                        Eigen::Ref<Eigen::MatrixXd> R) const noexcept;
  /// dR/dt at s (with basis R from null_space_basis) moving with x'.
  void null_space_basis_rate(const Eigen::Ref<const Eigen::VectorXd>& s,
                             const Eigen::Ref<const Eigen::MatrixXd>& R,
                             const Eigen::Ref<const Eigen::VectorXd>& dx,
                             Eigen::Ref<Eigen::MatrixXd> dR) const noexcept;

  /// Both distances to singularity at s with basis R.
  SingularityMeasure singularity(const Eigen::Ref<const Eigen::VectorXd>& s,
                                 const Eigen::Ref<const Eigen::MatrixXd>& R) const noexcept;
  /// Convenience: inverse kinematics, R and the measure at pose x; false when unreachable.
  bool singularity_at(const Eigen::Ref<const Eigen::VectorXd>& x,
                      SingularityMeasure& out) const noexcept;

  /// Sizes every member of a ReducedTerms for this robot (allocation-free: fixed capacity).
  void resize(ReducedTerms& terms) const;
  /// Evaluates every term of (2) at (x, x'); false when x is unreachable or singular.
  bool reduced_terms(const Eigen::Ref<const Eigen::VectorXd>& x,
                     const Eigen::Ref<const Eigen::VectorXd>& dx,
                     ReducedTerms& terms) const noexcept;
  /// x'' from (2) for generalized force FM = R^T T u (n), after reduced_terms():
  /// x'' = (R^T M R)^{-1} (R^T g - R^T M R' x' + FM).
  void reduced_acceleration(const ReducedTerms& terms, const Eigen::Ref<const Eigen::VectorXd>& FM,
                            Eigen::Ref<Eigen::VectorXd> ddx) const noexcept;
  /// Exact partial derivatives of x'' of (2) with respect to the pose x and the velocity x', at
  /// the state reduced_terms() was evaluated at (the linearisation's dF/dX; issue 14):
  ///   x'' = (R^T M R)^{-1} (R^T g - R^T M R' x' + FM + R^T T tau),
  /// with the generalized force FM and the drive torques tau held fixed. Pass ddx = x'' at that
  /// state and the same input: two-step design, u = FM and an empty drive_torque; direct
  /// design, FM = 0 and drive_torque = u (m), whose R^T T u then varies with x.
  /// Outputs, n x n each: d_ddx_d_x = dx''/dx [1/s^2, with m and rad as x mixes them] and
  /// d_ddx_d_dx = dx''/dx' [1/s]. Allocation-free; the maths is written out at the definition.
  void reduced_acceleration_derivatives(const ReducedTerms& terms,
                                        const Eigen::Ref<const Eigen::VectorXd>& ddx,
                                        const Eigen::Ref<const Eigen::VectorXd>& drive_torque,
                                        Eigen::Ref<Eigen::MatrixXd> d_ddx_d_x,
                                        Eigen::Ref<Eigen::MatrixXd> d_ddx_d_dx) const noexcept;

 private:
  /// dC_i/dx (2 x n) at x.
  void attachment_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, int arm,
                           Eigen::Ref<Eigen::MatrixXd> J) const noexcept;

  /// block_terms() (ds given) or constraint_blocks() (ds null).
  void fill_blocks(const Eigen::Ref<const Eigen::VectorXd>& s,
                   const Eigen::Ref<const Eigen::VectorXd>* ds, BlockTerms& out) const noexcept;

  RobotDescription d_;
  int n_;
  int m_;
  InputMatrix T_;
};

}  // namespace pgpc
