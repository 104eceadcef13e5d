#include "control/predictive_law.hpp"

#include <cmath>
#include <stdexcept>

namespace pgpc {

void resize_prediction(Prediction& p, int horizon, int outputs, int inputs, bool velocities) {
  p.f.setZero(horizon * outputs);
  p.G.setZero(horizon * outputs, horizon * inputs);
  p.fv.setZero(velocities ? horizon * outputs : 0);
  p.Gv.setZero(velocities ? horizon * outputs : 0, velocities ? horizon * inputs : 0);
}

void predict(const DiscreteModel& m, const Eigen::Ref<const Eigen::VectorXd>& X, int horizon,
             int outputs, Prediction& out) noexcept {
  const int n = outputs;
  const int nu = static_cast<int>(m.B.cols());
  // Walk the free response X_j = A X_{j-1} + d and the Markov blocks A^p B together.
  StateVector Xj = X, next(X.size());
  StateInputMatrix ApB = m.B, next_B(m.B.rows(), m.B.cols());
  for (int j = 0; j < horizon; ++j) {
    next.noalias() = m.A * Xj;
    Xj = next + m.d;
    out.f.segment(j * n, n) = Xj.head(n);
    const bool velocities = out.fv.size() > 0;
    if (velocities) out.fv.segment(j * n, n) = Xj.segment(n, n);
    // C A^j B fills the j-th block sub-diagonal of the Toeplitz G (C' A^j B that of G_v).
    for (int i = 0; i + j < horizon; ++i) {
      out.G.block((i + j) * n, i * nu, n, nu) = ApB.topRows(n);
      if (velocities) out.Gv.block((i + j) * n, i * nu, n, nu) = ApB.middleRows(n, n);
    }
    next_B.noalias() = m.A * ApB;
    ApB = next_B;
  }
}

void PredictiveLaw::configure(const LawSettings& settings, int outputs, int inputs) {
  if (settings.horizon < 1) throw std::invalid_argument("horizon must be >= 1");
  if (!(settings.lambda >= 0.0)) throw std::invalid_argument("lambda must be >= 0");
  if (!(settings.smoothing >= 0.0)) throw std::invalid_argument("smoothing must be >= 0");
  if (!(settings.velocity_weight >= 0.0)) throw std::invalid_argument("velocity_weight must be >= 0");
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
}

LawStatus PredictiveLaw::solve(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                               const Eigen::Ref<const Eigen::VectorXd>& wv,
                               const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                               Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept {
  return s_.solver == Solver::kClassical ? solve_classical(p, w, wv, u_prev, u_all, sqrt_J)
                                         : solve_square_root(p, w, wv, u_prev, u_all, sqrt_J);
}

double PredictiveLaw::criterion_root(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                                     const Eigen::Ref<const Eigen::VectorXd>& wv,
                                     const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                     const Eigen::Ref<const Eigen::VectorXd>& u_all) noexcept {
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

LawStatus PredictiveLaw::solve_classical(const Prediction& p, const Eigen::Ref<const Eigen::VectorXd>& w,
                                         const Eigen::Ref<const Eigen::VectorXd>& wv,
                                         const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                         Eigen::Ref<Eigen::VectorXd> u_all, double& sqrt_J) noexcept {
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
  for (Eigen::Index i = 0; i < ev.size(); ++i) eig_tmp_(i) = ev(i) > cut ? eig_tmp_(i) / ev(i) : 0.0;
  u_all.noalias() = eig_.eigenvectors() * eig_tmp_;
  return LawStatus::kPseudoInverse;
}

LawStatus PredictiveLaw::solve_square_root(const Prediction& p,
                                           const Eigen::Ref<const Eigen::VectorXd>& w,
                                           const Eigen::Ref<const Eigen::VectorXd>& wv,
                                           const Eigen::Ref<const Eigen::VectorXd>& u_prev,
                                           Eigen::Ref<Eigen::VectorXd> u_all,
                                           double& sqrt_J) noexcept {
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
      cod_.compute(stacked_.topLeftCorner(cols, cols).triangularView<Eigen::Upper>().toDenseMatrix());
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

}  // namespace pgpc
