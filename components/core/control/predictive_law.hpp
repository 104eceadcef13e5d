#pragma once
// Prediction (7)-(8) and the minimisation of the criterion (9), classically (11) and in square-
// root form (13)-(16).
//
// Prediction over the horizon N from X(k+1) = A X + B u + d, x = C X, C = [I 0]:
//   x^ = f + G u,   x^ = [x^(k+1); ...; x^(k+N)],  u = [u(k); ...; u(k+N-1)]            (7)
//   f_j = C A^j X(k) + C (I + A + ... + A^{j-1}) d,   G_{j,i} = C A^{j-1-i} B (i < j)   (8)
// Criterion, with the actuator-smoothing term added (du: input increments, u(k-1) the last
// applied input):
//   J = |x^ - w|^2 + lambda |u|^2 + mu |D u - d0|^2,   (D u - d0)_i = u(k+i) - u(k+i-1)  (9)
//
// The tracking criterion (issue 9, the default; `criterion: paper` keeps (9) exactly) adds the
// predicted velocities against the planned ones, v^ = f_v + G_v u (the lower half of the state
// in (7)-(8): f_v,j = C' A^j X + ..., G_v,{j,i} = C' A^{j-1-i} B, C' = [0 I]):
//   J_t = J + q_v |v^ - w'|^2,   q_v = velocity_weight [s^2].
// (9) weighs the pose only at the samples, so an input sequence that reaches w(k+j) at the
// samples while the platform swings between them is optimal: with lambda = 1e-12 the optimum
// alternates at the sampling frequency (FM +-2e-4 N m at rest, for ever). Weighing the
// velocity at the samples removes that freedom: a swing between samples moves the platform at
// the samples. With q_v = (0.2 Ts)^2 the velocity error counts as the position error it makes
// over a fifth of a sample. The square-root law stacks sqrt(q_v) [G_v | w' - f_v] as more rows.
//
// lambda convention: the configured `lambda` is the weight of u^T u in (9), so (11) reads
// u = (G^T G + lambda I)^{-1} G^T (w - f). The paper's root form (13) writes lambda^T lambda;
// here its lambda matrix is sqrt(lambda) I, so both laws minimise the same J and give the same
// u. This is the convention that reproduces the paper's figures: with u in newtons, lambda =
// 1e-12 gives micrometre errors (Fig. 3) and 5e-8 millimetre errors (Fig. 4); read as the
// root-form lambda (J weight lambda^2), 5e-8 would weigh 2.5e-15 and change nothing.
//
// Square root (13)-(16): Householder QR of the stacked system
//   [G; sqrt(lambda) I; sqrt(mu) D] u = [w - f; 0; sqrt(mu) d0]   ->   [R; 0] u = [c1; c_z],
// back substitution R u = c1, and sqrt(J) = |c_z| exactly.  G^T G is never formed there.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "control/linear_model.hpp"

namespace pgpc {

enum class Solver { kClassical, kSquareRoot };

/// f and G of (7)-(8).
struct Prediction {
  Eigen::VectorXd f;   ///< N n
  Eigen::MatrixXd G;   ///< N n x N n_u
  Eigen::VectorXd fv;  ///< N n, the velocities' free response (empty unless asked for)
  Eigen::MatrixXd Gv;  ///< N n x N n_u (empty unless asked for)
};

/// Sizes a Prediction (allocates; call at configure time); velocities: also f_v and G_v.
void resize_prediction(Prediction& p, int horizon, int outputs, int inputs, bool velocities = false);
/// Fills f and G (and f_v, G_v where sized) from the discrete model at state X; no heap
/// allocation.
void predict(const DiscreteModel& model, const Eigen::Ref<const Eigen::VectorXd>& X, int horizon,
             int outputs, Prediction& out) noexcept;

enum class LawStatus {
  kOk,
  kPseudoInverse,  ///< lambda = mu = 0 and singular: the minimum-norm solution (classical: the
                   ///< eigen-decomposed normal matrix; square root: a COD of R)
  kFailed,         ///< non-finite data or factorisation failure; u is zero
};

struct LawSettings {
  Solver solver = Solver::kSquareRoot;
  int horizon = 10;         ///< N
  double lambda = 1e-12;    ///< weight of |u|^2 in (9)
  double smoothing = 0.0;   ///< mu, weight of |du|^2
  double velocity_weight = 0.0;  ///< q_v [s^2], weight of |v^ - w'|^2 (0: the paper's (9))
  double pinv_tolerance = 1e-13;  ///< relative eigenvalue cut-off of the pseudo-inverse
};

class PredictiveLaw {
 public:
  /// outputs: n (the pose size), inputs: n_u. Allocates every workspace.
  void configure(const LawSettings& settings, int outputs, int inputs);

  /// Minimises J with the configured solver. u_all (N n_u) receives the whole input sequence;
  /// u(k) is its first block. wv holds the planned velocities at the samples of w (N n; read only
  /// with velocity_weight > 0). u_prev is u(k-1) for the smoothing term. No heap allocation.
  LawStatus solve(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                  const Eigen::Ref<const Eigen::VectorXd>& wv,
                  const Eigen::Ref<const Eigen::VectorXd>& u_prev, Eigen::Ref<Eigen::VectorXd> u_all,
                  double& sqrt_J) noexcept;
  /// Both laws, callable directly (the equivalence tests compare them on one problem).
  LawStatus solve_classical(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                  const Eigen::Ref<const Eigen::VectorXd>& wv,
                            const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                            Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept;
  LawStatus solve_square_root(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                  const Eigen::Ref<const Eigen::VectorXd>& wv,
                              const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                              Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept;

  /// sqrt(J) of (9) for a given input sequence, evaluated directly (no factorisation).
  double criterion_root(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                  const Eigen::Ref<const Eigen::VectorXd>& wv,
                        const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                        const Eigen::Ref<const Eigen::VectorXd>& u_all) noexcept;

  const LawSettings& settings() const { return s_; }
  int rows() const { return static_cast<int>(stacked_.rows()); }

 private:
  LawStatus pseudo_inverse_solve(Eigen::Ref<Eigen::VectorXd> u_all) noexcept;

  LawSettings s_;
  int ny_ = 0;  ///< N n
  int nu_all_ = 0;  ///< N n_u
  int nu_ = 0;
  // Classical workspace.
  Eigen::MatrixXd H_;
  Eigen::VectorXd rhs_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_;
  Eigen::VectorXd eig_tmp_;
  // Square-root workspace: [A | b] triangularised in place.
  Eigen::MatrixXd stacked_;
  Eigen::VectorXd householder_;
  Eigen::RowVectorXd row_tmp_;
  Eigen::VectorXd residual_;
  // The rank-deficient fallback (lambda = mu = 0): COD of the triangle R (its solve allocates;
  // no regularised criterion reaches it).
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod_;
};

}  // namespace pgpc
