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
// Square root (13)-(16), dense (`solver: square_root_dense`): Householder QR of the stacked system
//   [G; sqrt(q_v) G_v; sqrt(lambda) I; sqrt(mu) D] u = [w - f; sqrt(q_v)(w' - f_v); 0; sqrt(mu) d0]
//   ->   [R; 0] u = [c1; c_z],
// back substitution R u = c1, and sqrt(J) = |c_z| exactly.  G^T G is never formed there.
//
// Square root, structured (`solver: square_root`, the default; issue 14): the same criterion,
// minimised by a square-root Riccati recursion that walks the stages of the model instead of
// the condensed G (predictive_law.cpp, solve_square_root_structured, writes the steps out):
//   z_j = [X_j; u_{j-1}; 1]  (u_{j-1} only with mu > 0; the 1 carries d, w and d0)
//   cost-to-go V_j(z_j) = |S_j z_j|^2, S_j upper triangular (n_w x n_w, n_w = 2n + [mu] n_u + 1)
//   S_N: the output rows at X_N, [C 0 -w_N; sqrt(q_v) C' 0 -sqrt(q_v) w'_N]
//   stage j: Householder QR of [S_{j+1} [B; I; 0] | S_{j+1} [A 0 d; 0 0 0; 0 0 1]]
//                               [sqrt(lambda) I  | 0                       ]
//                               [sqrt(mu) I      | [0 -sqrt(mu) I 0]       ]
//                               [0               | output rows at X_j      ]  (j >= 1)
//            -> [R_uu,j R_uz,j; 0 S_j],  u_j = -R_uu,j^{-1} R_uz,j z_j
//   stage 0 with z_0 = [X(k); u(k-1); 1] known: QR of [W_u | W_z z_0] -> [R_uu,0 c1; 0 c_z],
//   sqrt(J) = |c_z| exactly (the minimum of J, as the dense QR gives it); then the input
//   sequence forward: u_0 = -R_uu,0^{-1} c1, X_{j+1} = A X_j + B u_j + d, u_j as above.
// Each stage is an orthogonal transformation of rows of the sparse (state-carrying) form of the
// same least-squares problem, so no normal matrix is formed here either. A rank-deficient R_uu,j
// is possible only with lambda = mu = 0 (otherwise sigma_min(R_uu,j) >= sqrt(lambda + mu)):
// that case falls back to the dense route (a COD of its R), which needs the condensed G.
//
// Operations (flops; n_u inputs, n poses, n_x = 2n states, N stages; v, l, s are 1 when the
// velocity, lambda and smoothing terms are on, else 0; in brackets the two-step design, n = n_u =
// 3, lambda > 0, paper criterion / tracking criterion):
//   classical (11):  G^T G 2 N n (1 + v) (N n_u)^2, Cholesky (N n_u)^3 / 3, solves 2 (N n_u)^2,
//                    cubic in N [N = 10: 67 / 122 kflop; N = 40: 4.1 / 7.6 Mflop]
//   dense QR (16):   2 c^2 (r - c / 3), c = N n_u + 1 columns, r = N (n (1 + v) + n_u (l + s))
//                    rows: cubic in N [N = 10: 96 / 153 kflop; N = 40: 5.8 / 9.4 Mflop]
//   structured:      per stage 2 n_x^2 (n_u + n_x + 1) for S_{j+1} [B A d], and the QR of the
//                    stage matrix (n_c = n_u + n_w columns, n_r = n_w + n_u (l + s) + n (1 + v)
//                    rows), sum_k 4 (n_r - k)(n_c - k - 1) ~ 2 n_c^2 (n_r - n_c / 3): linear in N
//                    [2.5 / 2.8 kflop a stage; N = 10: 26 / 29 kflop; N = 40: 104 / 116 kflop]
// Instruction counts (callgrind) and times are in README.md; the stage QR and the products run
// with their sizes fixed at compile time for n = 3, n_u = 3 or 4, lambda > 0 (the laboratory
// robots' geometries), generic loops otherwise.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "control/linear_model.hpp"

namespace pgpc {

enum class Solver {
  kClassical,        ///< (11), the normal equations with Cholesky (`classical`)
  kSquareRoot,       ///< (13)-(16) by the structured recursion over the stages (`square_root`)
  kSquareRootDense,  ///< (13)-(16) by a dense QR of the stacked condensed system
                     ///< (`square_root_dense`)
};

/// The problem over the horizon: the model form (A, B, d from X0; the structured law reads it)
/// and the condensed form (7)-(8) (f, G; the dense laws read it), which is sized only when asked
/// for (it costs O(N^2) to fill).
struct Prediction {
  int horizon = 0;  ///< N
  int outputs = 0;  ///< n (the pose x = C X = X.head(n); its velocity X.tail(n))
  StateMatrix A;    ///< X(k+1) = A X + B u + d, constant over the horizon (6)
  StateInputMatrix B;
  StateVector d;
  StateVector X0;      ///< X(k)
  Eigen::VectorXd f;   ///< N n
  Eigen::MatrixXd G;   ///< N n x N n_u
  Eigen::VectorXd fv;  ///< N n, the velocities' free response (empty unless asked for)
  Eigen::MatrixXd Gv;  ///< N n x N n_u (empty unless asked for)

  bool condensed() const { return G.size() > 0; }
};

/// Sizes a Prediction (allocates; call at configure time); velocities: also f_v and G_v;
/// condensed = false: only the model form (f, G, f_v, G_v stay empty).
void resize_prediction(Prediction& p, int horizon, int outputs, int inputs, bool velocities = false,
                       bool condensed = true);
/// Stores the model form (A, B, d, X) and fills f and G (and f_v, G_v) where sized; no heap
/// allocation.
void predict(const DiscreteModel& model, const Eigen::Ref<const Eigen::VectorXd>& X, int horizon,
             int outputs, Prediction& out) noexcept;
/// Fills the condensed form of p (sized) from its model form; no heap allocation.
void condense(Prediction& p) noexcept;

enum class LawStatus {
  kOk,
  kPseudoInverse,  ///< lambda = mu = 0 and singular: the minimum-norm solution (classical: the
                   ///< eigen-decomposed normal matrix; square root: a COD of R)
  kFailed,         ///< non-finite data or factorisation failure; u is zero
};

struct LawSettings {
  Solver solver = Solver::kSquareRoot;
  int horizon = 10;               ///< N
  double lambda = 1e-12;          ///< weight of |u|^2 in (9)
  double smoothing = 0.0;         ///< mu, weight of |du|^2
  double velocity_weight = 0.0;   ///< q_v [s^2], weight of |v^ - w'|^2 (0: the paper's (9))
  double pinv_tolerance = 1e-13;  ///< relative eigenvalue cut-off of the pseudo-inverse
};

class PredictiveLaw {
 public:
  /// outputs: n (the pose size), inputs: n_u. Allocates every workspace.
  void configure(const LawSettings& settings, int outputs, int inputs);

  /// Minimises J with the configured solver (kSquareRoot reads the model form of p, the others the
  /// condensed form). u_all (N n_u) receives the whole input sequence;
  /// u(k) is its first block. wv holds the planned velocities at the samples of w (N n; read only
  /// with velocity_weight > 0). u_prev is u(k-1) for the smoothing term. No heap allocation.
  LawStatus solve(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                  const Eigen::Ref<const Eigen::VectorXd>& wv,
                  const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                  Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept;
  /// The three forms, callable directly (the equivalence tests compare them on one problem). The
  /// dense ones need the condensed form (kFailed without it).
  LawStatus solve_classical(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                            const Eigen::Ref<const Eigen::VectorXd>& wv,
                            const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                            Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept;
  LawStatus solve_square_root_dense(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                                    const Eigen::Ref<const Eigen::VectorXd>& wv,
                                    const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                    Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept;
  /// The structured recursion; reads only the model form, except in the rank-deficient case
  /// (lambda = mu = 0), which falls back to solve_square_root_dense.
  LawStatus solve_square_root_structured(const Prediction& p,
                                         const Eigen::Ref<const Eigen::VectorXd>& w,
                                         const Eigen::Ref<const Eigen::VectorXd>& wv,
                                         const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                         Eigen::Ref<Eigen::VectorXd> u_all,
                                         double& sqrt_J) noexcept;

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
  int ny_ = 0;      ///< N n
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
  // Structured workspace (sizes of the header comment): the stage matrix, triangularised in
  // place; the cost-to-go factor S_{j+1}; [R_uu,j R_uz,j] of every stage; z_j.
  int nx_ = 0;  ///< n_x = 2n
  int np_ = 0;  ///< n_u with smoothing (u_{j-1} in z), else 0
  int nw_ = 0;  ///< n_x + n_p + 1
  int stage_rows_ = 0;
  Eigen::MatrixXd stage_;       ///< stage_rows_ x (n_u + n_w)
  Eigen::MatrixXd cost_to_go_;  ///< S, n_w x n_w upper triangular
  Eigen::MatrixXd gains_;       ///< n_u x N (n_u + n_w): [R_uu,j R_uz,j] at columns j (n_u + n_w)
  Eigen::VectorXd z_;           ///< n_w
  Eigen::VectorXd x_next_;      ///< n_x
  /// The stage QR with its sizes fixed at compile time, where configure() found one for them.
  void (*fixed_stage_)(double* stage, bool first_stage) noexcept = nullptr;
  void (*fixed_products_)(const double* S, Eigen::Index ls, const double* BA, double* stage,
                          Eigen::Index ld, bool first_stage) noexcept = nullptr;
  Eigen::MatrixXd model_;  ///< [B A], n_x x (n_u + n_x)
};

}  // namespace pgpc
