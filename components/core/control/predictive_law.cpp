#include "control/predictive_law.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace pgpc {

namespace {

/// One Householder reflection of the column-major a (leading dimension ld): rows [p, m) of
/// column k are reflected onto a(p, k) (a(p+1.., k) = 0), and the same reflection is applied to
/// columns (k, cols). Nothing to do when a(p+1.., k) is already zero. The columns are taken two
/// at a time (independent sums, the Householder vector loaded once for both). The bounds are
/// ints, or std::integral_constant where the sizes are known at compile time (the same
/// arithmetic in the same order, so the same bits, with the loops unrolled).
template <typename Ld, typename K, typename P, typename M, typename Cols>
inline void reflect_column(double* a, Ld ld, K k, P p, M m, Cols cols) noexcept {
  double* x = a + k * ld;
  double sigma = 0.0;
  for (int i = p + 1; i < m; ++i) sigma += x[i] * x[i];
  if (sigma == 0.0) return;
  const double x0 = x[p];
  const double norm = std::sqrt(x0 * x0 + sigma);
  const double alpha = x0 > 0.0 ? -norm : norm;
  x[p] = x0 - alpha;  // v = [x0 - alpha; x(p+1..)], |v(0)| = |x0| + norm: no cancellation
  const double tau = 2.0 / (x[p] * x[p] + sigma);
  const double* v = x + p;
  const int len = m - p;
  int c = k + 1;
  for (; c + 1 < cols; c += 2) {
    double* y0 = a + c * ld + p;
    double* y1 = y0 + ld;
    double t0 = 0.0, t1 = 0.0;
    for (int i = 0; i < len; ++i) {
      t0 += v[i] * y0[i];
      t1 += v[i] * y1[i];
    }
    t0 *= tau;
    t1 *= tau;
    for (int i = 0; i < len; ++i) {
      y0[i] -= t0 * v[i];
      y1[i] -= t1 * v[i];
    }
  }
  if (c < cols) {
    double* y = a + c * ld + p;
    double t = 0.0;
    for (int i = 0; i < len; ++i) t += v[i] * y[i];
    t *= tau;
    for (int i = 0; i < len; ++i) y[i] -= t * v[i];
  }
  x[p] = alpha;
  for (int i = p + 1; i < m; ++i) x[i] = 0.0;
}

template <int N>
using Int = std::integral_constant<int, N>;

/// reflect_column with every size known at compile time (pivot row K). The sums v^T y of all
/// the columns run together, row by row, so that they do not wait on each other; each is still
/// summed over the rows in order, so the result is the generic form's to the bit.
template <int LD, int K, int M, int COLS>
inline void reflect_column_fixed(double* a) noexcept {
  constexpr int kLen = M - K, kCols = COLS - K - 1;
  constexpr std::size_t kSums = kCols > 0 ? static_cast<std::size_t>(kCols) : 1;
  double* x = a + K * LD + K;
  double sigma = 0.0;
#pragma GCC unroll 32
  for (int i = 1; i < kLen; ++i) sigma += x[i] * x[i];
  if (sigma == 0.0) return;
  const double x0 = x[0];
  const double norm = std::sqrt(x0 * x0 + sigma);
  const double alpha = x0 > 0.0 ? -norm : norm;
  x[0] = x0 - alpha;
  const double tau = 2.0 / (x[0] * x[0] + sigma);
  if constexpr (kCols > 0) {
    double* y = x + LD;
    double t[kSums] = {};
#pragma GCC unroll 32
    for (int i = 0; i < kLen; ++i) {
#pragma GCC unroll 32
      for (int c = 0; c < kCols; ++c) t[c] += x[i] * y[c * LD + i];
    }
#pragma GCC unroll 32
    for (int c = 0; c < kCols; ++c) {
      const double tc = t[c] * tau;
#pragma GCC unroll 32
      for (int i = 0; i < kLen; ++i) y[c * LD + i] -= tc * x[i];
    }
  }
  x[0] = alpha;
#pragma GCC unroll 32
  for (int i = 1; i < kLen; ++i) x[i] = 0.0;
}

/// Reflections of columns K..KEND-1 (pivot row = column) over rows [K, M), applied to the
/// columns up to COLS, all sizes known at compile time.
template <int LD, int K, int KEND, int M, int COLS>
inline void reflect_columns(double* a) noexcept {
  if constexpr (K < KEND) {
    reflect_column_fixed<LD, K, M, COLS>(a);
    reflect_columns<LD, K + 1, KEND, M, COLS>(a);
  }
}

/// The QR of one stage matrix (solve_square_root_structured): phase 1 reflects the n_u input
/// columns over the rows that hold inputs ([k, input_rows)); phase 2 (not at the first stage,
/// whose z is known) the n_w columns of z over all rows. The fixed-size form for the common
/// geometries; the generic one for any other.
template <int LD, int NU, int NC, int R1>
void triangularise_stage_fixed(double* W, bool first_stage) noexcept {
  if (first_stage) {
    reflect_columns<LD, 0, NU, R1, NU + 1>(W);
    return;
  }
  reflect_columns<LD, 0, NU, R1, NC>(W);
  reflect_columns<LD, NU, NC, LD, NC>(W);
}

/// W(0..n_x-1, 0..n_u+n_x-1) = S_x [B A] (first stage: S_x B), S_x the first n_x rows and
/// columns of S (upper triangular), [B A] contiguous with n_x rows; sizes fixed.
template <int NX, int NU>
void stage_products_fixed(const double* S, Eigen::Index ls, const double* BA, double* W,
                          Eigen::Index ld, bool first_stage) noexcept {
  using Stride = Eigen::OuterStride<>;
  const Eigen::Map<const Eigen::Matrix<double, NX, NX>, 0, Stride> Sx(S, Stride(ls));
  if (first_stage) {
    Eigen::Map<Eigen::Matrix<double, NX, NU>, 0, Stride>(W, Stride(ld)) =
        Sx.lazyProduct(Eigen::Map<const Eigen::Matrix<double, NX, NU>>(BA));
  } else {
    Eigen::Map<Eigen::Matrix<double, NX, NU + NX>, 0, Stride>(W, Stride(ld)) =
        Sx.lazyProduct(Eigen::Map<const Eigen::Matrix<double, NX, NU + NX>>(BA));
  }
}

void triangularise_stage_generic(double* W, Eigen::Index ld, int nu, int nc, int input_rows,
                                 int rows, bool first_stage) noexcept {
  const int cols = first_stage ? nu + 1 : nc;
  for (int k = 0; k < nu; ++k) reflect_column(W, ld, k, k, input_rows, cols);
  if (first_stage) return;
  for (int k = nu; k < nc; ++k) reflect_column(W, ld, k, k, rows, nc);
}

/// Solves the upper-triangular R u = -r (n_u x n_u, column-major, leading dimension ld) in place.
inline void back_substitute_negated(const double* R, Eigen::Index ld, int nu, double* u) noexcept {
  for (int i = nu - 1; i >= 0; --i) {
    double t = -u[i];
    for (int c = i + 1; c < nu; ++c) t -= R[i + c * ld] * u[c];
    u[i] = t / R[i + i * ld];
  }
}

}  // namespace

void resize_prediction(Prediction& p, int horizon, int outputs, int inputs, bool velocities,
                       bool condensed) {
  p.horizon = horizon;
  p.outputs = outputs;
  p.A.setZero(2 * outputs, 2 * outputs);
  p.B.setZero(2 * outputs, inputs);
  p.d.setZero(2 * outputs);
  p.X0.setZero(2 * outputs);
  const int rows = condensed ? horizon * outputs : 0, cols = condensed ? horizon * inputs : 0;
  p.f.setZero(rows);
  p.G.setZero(rows, cols);
  p.fv.setZero(velocities ? rows : 0);
  p.Gv.setZero(velocities ? rows : 0, velocities ? cols : 0);
}

void predict(const DiscreteModel& m, const Eigen::Ref<const Eigen::VectorXd>& X, int horizon,
             int outputs, Prediction& out) noexcept {
  out.horizon = horizon;
  out.outputs = outputs;
  out.A = m.A;
  out.B = m.B;
  out.d = m.d;
  out.X0 = X;
  if (out.condensed()) condense(out);
}

void condense(Prediction& out) noexcept {
  const int n = out.outputs, horizon = out.horizon;
  const int nu = static_cast<int>(out.B.cols());
  // Walk the free response X_j = A X_{j-1} + d and the Markov blocks A^p B together.
  StateVector Xj = out.X0, next(out.X0.size());
  StateInputMatrix ApB = out.B, next_B(out.B.rows(), out.B.cols());
  for (int j = 0; j < horizon; ++j) {
    next.noalias() = out.A * Xj;
    Xj = next + out.d;
    out.f.segment(j * n, n) = Xj.head(n);
    const bool velocities = out.fv.size() > 0;
    if (velocities) out.fv.segment(j * n, n) = Xj.segment(n, n);
    // C A^j B fills the j-th block sub-diagonal of the Toeplitz G (C' A^j B that of G_v).
    for (int i = 0; i + j < horizon; ++i) {
      out.G.block((i + j) * n, i * nu, n, nu) = ApB.topRows(n);
      if (velocities) out.Gv.block((i + j) * n, i * nu, n, nu) = ApB.middleRows(n, n);
    }
    next_B.noalias() = out.A * ApB;
    ApB = next_B;
  }
}

void PredictiveLaw::configure(const LawSettings& settings, int outputs, int inputs) {
  if (settings.horizon < 1) throw std::invalid_argument("horizon must be >= 1");
  if (!(settings.lambda >= 0.0)) throw std::invalid_argument("lambda must be >= 0");
  if (!(settings.smoothing >= 0.0)) throw std::invalid_argument("smoothing must be >= 0");
  if (!(settings.velocity_weight >= 0.0))
    throw std::invalid_argument("velocity_weight must be >= 0");
  s_ = settings;
  nu_ = inputs;
  ny_ = settings.horizon * outputs;
  nu_all_ = settings.horizon * inputs;
  H_.setZero(nu_all_, nu_all_);
  rhs_.setZero(nu_all_);
  // Factorising the identity once sizes every internal workspace (compute() then never allocates).
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(nu_all_, nu_all_);
  llt_.compute(identity);
  eig_.compute(identity);
  eig_tmp_.setZero(nu_all_);
  const int rows = ny_ + (s_.velocity_weight > 0.0 ? ny_ : 0) + (s_.lambda > 0.0 ? nu_all_ : 0) +
                   (s_.smoothing > 0.0 ? nu_all_ : 0);
  stacked_.setZero(std::max(rows, nu_all_), nu_all_ + 1);
  householder_.setZero(stacked_.rows());
  row_tmp_.setZero(nu_all_ + 1);
  residual_.setZero(std::max(ny_, nu_all_));
  cod_ = Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(nu_all_, nu_all_);
  // Structured: z = [X; u_{j-1} (smoothing only); 1]; the stage matrix's rows are S_{j+1} M
  // (n_w), lambda (n_u), smoothing (n_u) and the outputs (n, 2n with velocities), at least
  // n_u + n_w so that S_j is square.
  nx_ = 2 * outputs;
  np_ = s_.smoothing > 0.0 ? inputs : 0;
  nw_ = nx_ + np_ + 1;
  stage_rows_ =
      nw_ + (s_.lambda > 0.0 ? inputs : 0) + np_ + (s_.velocity_weight > 0.0 ? 2 : 1) * outputs;
  stage_rows_ = std::max(stage_rows_, inputs + nw_);
  stage_.setZero(stage_rows_, inputs + nw_);
  // The fixed-size stage QR for the laboratory robots' geometries (n = 3; two-step n_u = 3 or
  // direct n_u = 4; lambda > 0; with or without smoothing and velocity rows); generic otherwise.
  fixed_stage_ = nullptr;
  fixed_products_ = nullptr;
  model_.setZero(nx_, inputs + nx_);
  if (nx_ == 6 && inputs == 3) fixed_products_ = &stage_products_fixed<6, 3>;
  if (nx_ == 6 && inputs == 4) fixed_products_ = &stage_products_fixed<6, 4>;
  const int input_rows = nw_ + (s_.lambda > 0.0 ? inputs : 0) + np_;
  const auto pick = [&](auto ld, auto nu, auto np) {
    constexpr int kNu = decltype(nu)::value, kNp = decltype(np)::value;
    constexpr int kNc = kNu + 6 + kNp + 1, kR1 = 6 + kNp + 1 + kNu + kNp;
    if (inputs == kNu && np_ == kNp && nx_ == 6 && s_.lambda > 0.0 && input_rows == kR1 &&
        stage_rows_ == decltype(ld)::value) {
      fixed_stage_ = &triangularise_stage_fixed<decltype(ld)::value, kNu, kNc, kR1>;
    }
  };
  // stage rows: R1 + 3 (paper) or R1 + 6 (velocity rows)
  pick(Int<13>{}, Int<3>{}, Int<0>{});
  pick(Int<16>{}, Int<3>{}, Int<0>{});
  pick(Int<19>{}, Int<3>{}, Int<3>{});
  pick(Int<22>{}, Int<3>{}, Int<3>{});
  pick(Int<14>{}, Int<4>{}, Int<0>{});
  pick(Int<17>{}, Int<4>{}, Int<0>{});
  pick(Int<22>{}, Int<4>{}, Int<4>{});
  pick(Int<25>{}, Int<4>{}, Int<4>{});
  cost_to_go_.setZero(nw_, nw_);
  gains_.setZero(inputs, settings.horizon * (inputs + nw_));
  z_.setZero(nw_);
  x_next_.setZero(nx_);
}

LawStatus PredictiveLaw::solve(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                               const Eigen::Ref<const Eigen::VectorXd>& wv,
                               const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                               Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept {
  switch (s_.solver) {
    case Solver::kClassical:
      return solve_classical(p, w, wv, u_prev, u_all, sqrt_J);
    case Solver::kSquareRootDense:
      return solve_square_root_dense(p, w, wv, u_prev, u_all, sqrt_J);
    case Solver::kSquareRoot:
      break;
  }
  return solve_square_root_structured(p, w, wv, u_prev, u_all, sqrt_J);
}

double PredictiveLaw::criterion_root(const Prediction& p,
                                     const Eigen::Ref<const Eigen::VectorXd>& w,
                                     const Eigen::Ref<const Eigen::VectorXd>& wv,
                                     const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                     const Eigen::Ref<const Eigen::VectorXd>& u_all) noexcept {
  if (!p.condensed()) return std::numeric_limits<double>::quiet_NaN();
  auto e = residual_.head(ny_);
  e.noalias() = p.G * u_all;
  e += p.f - w;
  double J = e.squaredNorm() + s_.lambda * u_all.squaredNorm();
  if (s_.velocity_weight > 0.0) {
    e.noalias() = p.Gv * u_all;
    e += p.fv - wv;
    J += s_.velocity_weight * e.squaredNorm();
  }
  if (s_.smoothing > 0.0) {
    double dj = (u_all.head(nu_) - u_prev).squaredNorm();
    for (int i = 1; i < s_.horizon; ++i) {
      dj += (u_all.segment(i * nu_, nu_) - u_all.segment((i - 1) * nu_, nu_)).squaredNorm();
    }
    J += s_.smoothing * dj;
  }
  return std::sqrt(J);
}

LawStatus PredictiveLaw::solve_classical(const Prediction& p,
                                         const Eigen::Ref<const Eigen::VectorXd>& w,
                                         const Eigen::Ref<const Eigen::VectorXd>& wv,
                                         const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                         Eigen::Ref<Eigen::VectorXd> u_all,
                                         double& sqrt_J) noexcept {
  if (!p.condensed()) {
    u_all.setZero();
    sqrt_J = std::numeric_limits<double>::quiet_NaN();
    return LawStatus::kFailed;
  }
  // (11) with smoothing: (G^T G + lambda I + mu D^T D) u = G^T (w - f) + mu D^T d0.
  H_.noalias() = p.G.transpose() * p.G;
  H_.diagonal().array() += s_.lambda;
  auto e = residual_.head(ny_);
  e = w - p.f;
  rhs_.noalias() = p.G.transpose() * e;
  if (s_.velocity_weight > 0.0) {
    // + q_v (G_v^T G_v u - G_v^T (w' - f_v))
    H_.noalias() += s_.velocity_weight * (p.Gv.transpose() * p.Gv);
    e = wv - p.fv;
    rhs_.noalias() += s_.velocity_weight * (p.Gv.transpose() * e);
  }
  if (s_.smoothing > 0.0) {
    // D^T D is block tridiagonal: 2I on the diagonal (I in the last block), -I beside it.
    const double mu = s_.smoothing;
    for (int i = 0; i < s_.horizon; ++i) {
      const double diag = i + 1 < s_.horizon ? 2.0 * mu : mu;
      H_.diagonal().segment(i * nu_, nu_).array() += diag;
      if (i + 1 < s_.horizon) {
        H_.block(i * nu_, (i + 1) * nu_, nu_, nu_).diagonal().array() -= mu;
        H_.block((i + 1) * nu_, i * nu_, nu_, nu_).diagonal().array() -= mu;
      }
    }
    rhs_.head(nu_) += mu * u_prev;
  }
  if (!H_.allFinite() || !rhs_.allFinite()) {
    u_all.setZero();
    sqrt_J = std::numeric_limits<double>::quiet_NaN();
    return LawStatus::kFailed;
  }
  LawStatus status = LawStatus::kOk;
  bool regular = s_.lambda > 0.0 || s_.smoothing > 0.0;
  if (regular) {
    llt_.compute(H_);
    regular = llt_.info() == Eigen::Success;
  }
  if (regular) {
    u_all = rhs_;
    llt_.solveInPlace(u_all);
  } else {
    status = pseudo_inverse_solve(u_all);
  }
  sqrt_J = criterion_root(p, w, wv, u_prev, u_all);
  return status;
}

LawStatus PredictiveLaw::pseudo_inverse_solve(Eigen::Ref<Eigen::VectorXd> u_all) noexcept {
  // Rank-revealing pseudo-inverse of the normal matrix (Lawson and Hanson): eigenvalues below
  // tolerance * largest are treated as zero, which gives the minimum-norm least-squares u.
  eig_.compute(H_);
  if (eig_.info() != Eigen::Success) {
    u_all.setZero();
    return LawStatus::kFailed;
  }
  const auto& ev = eig_.eigenvalues();
  const double cut = s_.pinv_tolerance * ev.cwiseAbs().maxCoeff();
  eig_tmp_.noalias() = eig_.eigenvectors().transpose() * rhs_;
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    eig_tmp_(i) = ev(i) > cut ? eig_tmp_(i) / ev(i) : 0.0;
  u_all.noalias() = eig_.eigenvectors() * eig_tmp_;
  return LawStatus::kPseudoInverse;
}

LawStatus PredictiveLaw::solve_square_root_dense(const Prediction& p,
                                                 const Eigen::Ref<const Eigen::VectorXd>& w,
                                                 const Eigen::Ref<const Eigen::VectorXd>& wv,
                                                 const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                                 Eigen::Ref<Eigen::VectorXd> u_all,
                                                 double& sqrt_J) noexcept {
  if (!p.condensed()) {
    u_all.setZero();
    sqrt_J = std::numeric_limits<double>::quiet_NaN();
    return LawStatus::kFailed;
  }
  // (14)-(15): stack A = [G; sqrt(q_v) G_v; sqrt(lambda) I; sqrt(mu) D],
  // b = [w - f; sqrt(q_v) (w' - f_v); 0; sqrt(mu) d0].
  const int cols = nu_all_;
  stacked_.setZero();
  stacked_.topLeftCorner(ny_, cols) = p.G;
  stacked_.col(cols).head(ny_) = w - p.f;
  int row = ny_;
  if (s_.velocity_weight > 0.0) {
    const double r = std::sqrt(s_.velocity_weight);
    stacked_.block(row, 0, ny_, cols) = r * p.Gv;
    stacked_.col(cols).segment(row, ny_) = r * (wv - p.fv);
    row += ny_;
  }
  if (s_.lambda > 0.0) {
    stacked_.block(row, 0, cols, cols).diagonal().setConstant(std::sqrt(s_.lambda));
    row += cols;
  }
  if (s_.smoothing > 0.0) {
    const double r = std::sqrt(s_.smoothing);
    for (int i = 0; i < s_.horizon; ++i) {
      stacked_.block(row + i * nu_, i * nu_, nu_, nu_).diagonal().setConstant(r);
      if (i > 0) stacked_.block(row + i * nu_, (i - 1) * nu_, nu_, nu_).diagonal().setConstant(-r);
    }
    stacked_.col(cols).segment(row, nu_) = r * u_prev;
    row += cols;
  }
  if (!stacked_.allFinite()) {
    u_all.setZero();
    sqrt_J = std::numeric_limits<double>::quiet_NaN();
    return LawStatus::kFailed;
  }
  const int rows = static_cast<int>(stacked_.rows());
  // (16): Householder triangularisation, b transformed along as the last column.
  double max_diag = 0.0;
  for (int j = 0; j < cols; ++j) {
    const int len = rows - j;
    auto x = stacked_.col(j).tail(len);
    const double norm = x.norm();
    if (norm == 0.0) continue;
    const double alpha = x(0) > 0.0 ? -norm : norm;
    auto v = householder_.head(len);
    v = x;
    v(0) -= alpha;
    const double vv = v.squaredNorm();
    auto block = stacked_.block(j, j, len, cols + 1 - j);
    auto tmp = row_tmp_.head(cols + 1 - j);
    tmp.noalias() = v.transpose() * block;
    tmp *= 2.0 / vv;
    block.noalias() -= v * tmp;
    max_diag = std::max(max_diag, std::abs(alpha));
  }
  // Rank check on the triangle (the configured tolerance is on the eigenvalues of the normal
  // matrix, so on R's diagonal it is its square root). A singular R (lambda = mu = 0 with
  // redundant inputs) has no unique solution: the minimum-norm one is that of R u = c1 (Q is
  // orthogonal, so min |A u - b| and min |R u - c1| have the same solutions), found by a
  // complete orthogonal decomposition of R. The normal matrix is never formed on this route.
  const double cut = std::sqrt(s_.pinv_tolerance) * max_diag;
  for (int j = 0; j < cols; ++j) {
    if (!(std::abs(stacked_(j, j)) > cut)) {
      cod_.setThreshold(std::sqrt(s_.pinv_tolerance));
      cod_.compute(
          stacked_.topLeftCorner(cols, cols).triangularView<Eigen::Upper>().toDenseMatrix());
      u_all = cod_.solve(stacked_.col(cols).head(cols));
      if (!u_all.allFinite()) {
        u_all.setZero();
        sqrt_J = std::numeric_limits<double>::quiet_NaN();
        return LawStatus::kFailed;
      }
      sqrt_J = criterion_root(p, w, wv, u_prev, u_all);
      return LawStatus::kPseudoInverse;
    }
  }
  u_all = stacked_.col(cols).head(cols);
  stacked_.topLeftCorner(cols, cols).triangularView<Eigen::Upper>().solveInPlace(u_all);
  sqrt_J = stacked_.col(cols).segment(cols, rows - cols).norm();
  return LawStatus::kOk;
}

LawStatus PredictiveLaw::solve_square_root_structured(
    const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
    const Eigen::Ref<const Eigen::VectorXd>& wv, const Eigen::Ref<const Eigen::VectorXd>& u_prev,
    Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept {
  const int N = s_.horizon, n = nx_ / 2, nx = nx_, nu = nu_, np = np_, nw = nw_, nc = nu + nw;
  const bool velocities = s_.velocity_weight > 0.0;
  const double root_lambda = std::sqrt(s_.lambda), root_mu = std::sqrt(s_.smoothing),
               root_qv = std::sqrt(s_.velocity_weight);
  const int lambda_rows = s_.lambda > 0.0 ? nu : 0;
  const int input_rows = nw + lambda_rows + np;  // rows of the stage matrix that hold u_j
  const int rows = stage_rows_;
  const auto fail = [&]() {
    u_all.setZero();
    sqrt_J = std::numeric_limits<double>::quiet_NaN();
    return LawStatus::kFailed;
  };
  if (!p.A.allFinite() || !p.B.allFinite() || !p.d.allFinite() || !p.X0.allFinite() ||
      !w.allFinite() || (velocities && !wv.allFinite()) || (np > 0 && !u_prev.allFinite())) {
    return fail();
  }
  const Eigen::Index ld = stage_.rows(), ls = cost_to_go_.rows(), lg = gains_.rows();
  double* W = stage_.data();
  double* S = cost_to_go_.data();
  const double* d = p.d.data();
  const int one = nw - 1;  // the index of the 1 in z

  // S_N: the output rows at X_N, already upper triangular (C = [I 0], C' = [0 I]).
  cost_to_go_.setZero();
  for (int i = 0; i < n; ++i) {
    S[i + i * ls] = 1.0;
    S[i + one * ls] = -w((N - 1) * n + i);
    if (velocities) {
      S[n + i + (n + i) * ls] = root_qv;
      S[n + i + one * ls] = -root_qv * wv((N - 1) * n + i);
    }
  }
  // [B A] contiguous (n_x rows), and A X(k) + d for the first stage.
  model_.leftCols(nu) = p.B;
  model_.rightCols(nx) = p.A;
  const double* BA = model_.data();
  x_next_.noalias() = p.A * p.X0;
  x_next_ += p.d;
  double max_diag = 0.0, min_diag = std::numeric_limits<double>::infinity();
  for (int j = N - 1; j >= 0; --j) {
    stage_.setZero();
    // Rows 0..n_w-1: S_{j+1} times z_{j+1} = [A X_j + B u_j + d; u_j; 1] in (u_j, z_j). S is
    // upper triangular (zeros stored below the diagonal): only its first n_x rows meet A, B, d.
    if (fixed_products_ != nullptr) {
      fixed_products_(S, ls, BA, W, ld, j == 0);
    } else {
      const int cols = j > 0 ? nu + nx : nu;
      for (int k = 0; k < cols; ++k) {
        double* col = W + k * ld;
        for (int c = 0; c < nx; ++c) {
          const double m = BA[c + k * nx];
          for (int r = 0; r < nx; ++r) col[r] += S[r + c * ls] * m;
        }
      }
    }
    for (int i = 0; i < np; ++i) {
      double* col = W + i * ld;
      for (int r = 0; r <= nx + i; ++r) col[r] += S[r + (nx + i) * ls];
    }
    // The column of the 1: S_{j+1} [d; 0; 1]; at the first stage z_0 = [X(k); u(k-1); 1] is
    // known, and one column b = [S_1 [A X(k) + d; 0; 1]; 0; -sqrt(mu) u(k-1)] takes the place of
    // the n_w columns of z (written to column n_u).
    double* one_col = W + (j > 0 ? nu + one : nu) * ld;
    const double* offset = j > 0 ? d : x_next_.data();
    for (int c = 0; c < nx; ++c) {
      for (int r = 0; r < nx; ++r) one_col[r] += S[r + c * ls] * offset[c];
    }
    for (int r = 0; r < nw; ++r) one_col[r] += S[r + one * ls];
    // lambda |u_j|^2 and mu |u_j - u_{j-1}|^2.
    for (int i = 0; i < lambda_rows; ++i) W[nw + i + i * ld] = root_lambda;
    for (int i = 0; i < np; ++i) {
      const int r = nw + lambda_rows + i;
      W[r + i * ld] = root_mu;
      if (j > 0) {
        W[r + (nu + nx + i) * ld] = -root_mu;
      } else {
        one_col[r] = -root_mu * u_prev(i);
      }
    }
    // The outputs at X_j (j >= 1; X_0 is the measurement): [C 0 -w_j; sqrt(q_v) C' 0 ...].
    if (j > 0) {
      const int r0 = input_rows;
      for (int i = 0; i < n; ++i) {
        W[r0 + i + (nu + i) * ld] = 1.0;
        W[r0 + i + (nu + one) * ld] = -w((j - 1) * n + i);
        if (velocities) {
          W[r0 + n + i + (nu + n + i) * ld] = root_qv;
          W[r0 + n + i + (nu + one) * ld] = -root_qv * wv((j - 1) * n + i);
        }
      }
    }
    // Eliminate u_j (only the rows that hold it), then triangularise the rest into S_j.
    const int cols = j > 0 ? nc : nu + 1;
    if (fixed_stage_ != nullptr) {
      fixed_stage_(W, j == 0);
    } else {
      triangularise_stage_generic(W, ld, nu, nc, input_rows, rows, j == 0);
    }
    for (int k = 0; k < nu; ++k) {
      const double r = std::abs(W[k + k * ld]);
      max_diag = std::max(max_diag, r);
      min_diag = std::min(min_diag, r);
    }
    double* gain = gains_.data() + j * nc * lg;
    for (int c = 0; c < cols; ++c) {
      for (int i = 0; i < nu; ++i) gain[i + c * lg] = W[i + c * ld];
    }
    if (j > 0) {
      cost_to_go_ = stage_.block(nu, nu, nw, nw);
    } else {
      // |c_z| of (16): the residual below the triangle is the root of the minimum of J.
      sqrt_J = stage_.col(nu).segment(nu, rows - nu).norm();
    }
  }
  if (s_.lambda == 0.0 && s_.smoothing == 0.0 &&
      !(min_diag > std::sqrt(s_.pinv_tolerance) * max_diag)) {
    // Rank deficient (redundant inputs, no regularisation): the minimum-norm solution needs the
    // whole problem at once; the dense route's COD gives it.
    return p.condensed() ? solve_square_root_dense(p, w, wv, u_prev, u_all, sqrt_J) : fail();
  }
  // Forward: u_0 = -R_uu,0^{-1} c1, then X_j and u_j = -R_uu,j^{-1} R_uz,j z_j.
  double* u = u_all.data();
  for (int i = 0; i < nu; ++i) u[i] = gains_(i, nu);
  back_substitute_negated(gains_.data(), lg, nu, u);
  z_.head(nx) = p.X0;
  z_(one) = 1.0;
  for (int j = 1; j < N; ++j) {
    const double* u_last = u + (j - 1) * nu;
    x_next_.noalias() = p.A * z_.head(nx);
    for (int i = 0; i < nu; ++i) x_next_ += p.B.col(i) * u_last[i];
    x_next_ += p.d;
    z_.head(nx) = x_next_;
    for (int i = 0; i < np; ++i) z_(nx + i) = u_last[i];
    const double* gain = gains_.data() + j * nc * lg;
    double* uj = u + j * nu;
    for (int i = 0; i < nu; ++i) {
      double t = 0.0;
      for (int c = 0; c < nw; ++c) t += gain[i + (nu + c) * lg] * z_(c);
      uj[i] = t;
    }
    back_substitute_negated(gain, lg, nu, uj);
  }
  if (!u_all.allFinite() || !std::isfinite(sqrt_J)) return fail();
  return LawStatus::kOk;
}

}  // namespace pgpc
