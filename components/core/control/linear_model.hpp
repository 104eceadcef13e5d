#pragma once
// Linearisation of the reduced ODE (2) and its exact zero-order-hold discretisation (6).
//
// State X = [x, x'] (2n), input u (n_u): the generalized forces FM in the two-step design
// (paper section 4, n_u = n) or the drive torques in the direct design (section 3, n_u = m).
//   X' = F(X, u) = [x'; (R^T M R)^{-1} (R^T g - R^T M R' x' + B_u u)],  B_u = I or R^T T.
// At the current estimate X0 and the last input u0:
//   X' ~ Ac X + Bc u + c,  c = F(X0, u0) - Ac X0 - Bc u0,
//   Ac = dF/dX = [0 I; dx''/dx dx''/dx'] (exact: RobotModel::reduced_acceleration_derivatives,
//   which writes the maths out; in the direct design the derivative of R^T T u0 is in it),
//   Bc = dF/du = [0; (R^T M R)^{-1} B_u] (exact: F is affine in u).
// One evaluation of (2) and its derivatives replace the 2 (2n) + 1 evaluations of central
// differences (issue 14), which stay as the tests' reference: tests/support/central_difference.hpp.
// Exact ZOH over Ts: exp([Ac Bc c; 0 0 0] Ts) = [A B d; 0 I 0; 0 0 1], so
//   X(k+1) = A X(k) + B u(k) + d.                                                        (6)
// The paper's (6) has no d; it is the affine part of the linearisation (gravity, and the
// Coriolis terms where X0 is not an equilibrium) and enters the free response f of (7).

#include <Eigen/Core>

#include "robot/robot_model.hpp"

namespace pgpc {

enum class Design { kTwoStep, kDirect };

inline constexpr int kMaxState = 2 * kMaxDof;
inline constexpr int kMaxInput = kMaxArms;

using StateVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxState, 1>;
using InputVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxInput, 1>;
using StateMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxState, kMaxState>;
using StateInputMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxState, kMaxInput>;

/// X(k+1) = A X(k) + B u(k) + d, x(k) = C X(k) with C = [I 0].
struct DiscreteModel {
  StateMatrix A;
  StateInputMatrix B;
  StateVector d;
  // The continuous model it came from (kept for tests and diagnostics).
  StateMatrix Ac;
  StateInputMatrix Bc;
  StateVector c;
};

enum class LinearizeStatus { kOk, kUnreachable, kNonFinite };

class Linearizer {
 public:
  /// fd_step: step of the central-difference reference for dF/dX [m, rad, m/s, rad/s]; the
  /// linearisation itself is exact and does not use it (kept for the tests' check and the
  /// controller's `linearization_step` setting).
  void configure(const RobotModel& model, Design design, double Ts, double fd_step = 1e-6);

  int state_size() const { return 2 * n_; }
  int input_size() const { return nu_; }
  double Ts() const { return Ts_; }
  Design design() const { return design_; }
  double fd_step() const { return fd_step_; }

  /// Linearises (2) at (X0, u0) and discretises it exactly; no heap allocation.
  LinearizeStatus linearize(const Eigen::Ref<const Eigen::VectorXd>& X0,
                            const Eigen::Ref<const Eigen::VectorXd>& u0,
                            DiscreteModel& out) noexcept;

  /// F(X, u) of the header comment; false when x is unreachable or singular.
  bool dynamics(const Eigen::Ref<const Eigen::VectorXd>& X,
                const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> dX) noexcept;

  /// Terms of (2) at the last point dynamics() succeeded on.
  const ReducedTerms& terms() const { return terms_; }

 private:
  const RobotModel* model_ = nullptr;
  Design design_ = Design::kTwoStep;
  int n_ = 0;
  int nu_ = 0;
  double Ts_ = 0.0;
  double fd_step_ = 1e-6;
  ReducedTerms terms_;
};

/// exp(E) for a small dense matrix (scaling and squaring with a Taylor series); used for the
/// ZOH discretisation. E and out have the same size, at most (2n + n_u + 1) square.
using AugmentedMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0,
                                      kMaxState + kMaxInput + 1, kMaxState + kMaxInput + 1>;
void matrix_exponential(const AugmentedMatrix& E, AugmentedMatrix& out) noexcept;

}  // namespace pgpc
