#include "control/drive_allocation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/QR>

namespace pgpc {

const char* to_string(AllocationStatus status) {
  switch (status) {
    case AllocationStatus::kOk: return "ok";
    case AllocationStatus::kSignInfeasible: return "sign_infeasible";
    case AllocationStatus::kLimitHit: return "limit_hit";
    case AllocationStatus::kSingular: return "singular";
    case AllocationStatus::kNonFinite: return "non_finite";
  }
  return "unknown";
}

void DriveAllocator::configure(const RobotModel& model, const AllocationSettings& settings) {
  s_ = settings;
  n_ = model.dof();
  m_ = model.arm_count();
  const auto sized = [&](const Eigen::VectorXd& v, const char* what) {
    if (v.size() != m_) {
      throw std::invalid_argument(std::string("allocation.") + what + ": expected " +
                                  std::to_string(m_) + " entries, got " + std::to_string(v.size()));
    }
  };
  sqrt_w_.setOnes(m_);
  if (s_.weighted) {
    sized(s_.weights, "weights");
    for (int i = 0; i < m_; ++i) {
      if (!(s_.weights(i) > 0.0)) throw std::invalid_argument("allocation.weights: must be > 0");
      sqrt_w_(i) = std::sqrt(s_.weights(i));
    }
  }
  tau_max_.resize(m_);
  for (int i = 0; i < m_; ++i) tau_max_(i) = model.description().arms[static_cast<std::size_t>(i)].torque_limit;
  lower_limit_ = -tau_max_;
  upper_limit_ = tau_max_;
  lower_sign_ = lower_limit_;
  upper_sign_ = upper_limit_;
  if (s_.antibacklash) {
    sized(s_.signs, "signs");
    if (!(s_.tau_min >= 0.0)) throw std::invalid_argument("allocation.tau_min: must be >= 0");
    for (int i = 0; i < m_; ++i) {
      if (s_.signs(i) != 1.0 && s_.signs(i) != -1.0) {
        throw std::invalid_argument("allocation.signs: each must be +1 or -1");
      }
      if (!(s_.tau_min < tau_max_(i))) {
        throw std::invalid_argument("allocation.tau_min: must be below every torque limit");
      }
      if (s_.signs(i) > 0) {
        lower_sign_(i) = s_.tau_min;
      } else {
        upper_sign_(i) = -s_.tau_min;
      }
    }
  }
  Q_.resize(m_, m_);
  R1_.resize(n_, n_);
}

bool DriveAllocator::factorize(const Eigen::Ref<const Eigen::MatrixXd>& RtT) noexcept {
  // K^T = W^{-1/2} (R^T T)^T = Q [R1; 0]; Q1 spans the range of K^T, Q2 the null space of K.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArms, kMaxDof> Kt(m_, n_);
  for (int i = 0; i < m_; ++i) Kt.row(i) = RtT.col(i).transpose() / sqrt_w_(i);
  Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArms, kMaxDof>>
      qr(Kt);
  Q_ = qr.householderQ();
  R1_ = qr.matrixQR().topRows(n_).triangularView<Eigen::Upper>();
  const double big = R1_.diagonal().cwiseAbs().maxCoeff();
  if (!(big > 0.0)) return false;
  return R1_.diagonal().cwiseAbs().minCoeff() > 1e-10 * big;
}

bool DriveAllocator::solve(const Eigen::Ref<const Eigen::VectorXd>& FM, const DriveVector& lower,
                           const DriveVector& upper, const Eigen::Ref<const Eigen::VectorXd>& u_pref,
                           DriveVector& u) noexcept {
  // v_p = Q1 R1^{-T} FM.
  PoseVector y = FM;
  R1_.transpose().triangularView<Eigen::Lower>().solveInPlace(y);
  DriveVector v(m_);
  v.noalias() = Q_.leftCols(n_) * y;
  const int k = m_ - n_;
  QpVector z0(k), z(k);
  const auto N = Q_.rightCols(k);
  const DriveVector v_pref = u_pref.cwiseProduct(sqrt_w_);
  z0.noalias() = N.transpose() * v_pref;
  // Bounds lower <= (v_p + N z) / sqrt_w <= upper as rows of A z >= b.
  QpConstraintMatrix A(2 * m_, k);
  QpBounds b(2 * m_);
  for (int i = 0; i < m_; ++i) {
    A.row(2 * i) = N.row(i);
    b(2 * i) = lower(i) * sqrt_w_(i) - v(i);
    A.row(2 * i + 1) = -N.row(i);
    b(2 * i + 1) = v(i) - upper(i) * sqrt_w_(i);
  }
  const QpStatus status = solve_projection_qp(z0, A, b, z, 1e-12);
  if (k > 0) v.noalias() += N * z;
  u = v.cwiseQuotient(sqrt_w_);
  return status == QpStatus::kOptimal;
}

AllocationStatus DriveAllocator::allocate(const Eigen::Ref<const Eigen::MatrixXd>& RtT,
                                          const Eigen::Ref<const Eigen::VectorXd>& FM,
                                          const Eigen::Ref<const Eigen::VectorXd>& u_pref,
                                          AllocationResult& out) noexcept {
  out.torque.setZero(m_);
  out.fm_scale = 0.0;
  out.fm_residual = 0.0;
  if (!RtT.allFinite() || !FM.allFinite() || u_pref.size() != m_ || !u_pref.allFinite()) {
    return out.status = AllocationStatus::kNonFinite;
  }
  if (!factorize(RtT)) return out.status = AllocationStatus::kSingular;

  DriveVector u(m_);
  out.status = AllocationStatus::kOk;
  if (solve(FM, lower_sign_, upper_sign_, u_pref, u)) {
    out.fm_scale = 1.0;
  } else if (s_.antibacklash && solve(FM, lower_limit_, upper_limit_, u_pref, u)) {
    out.status = AllocationStatus::kSignInfeasible;
    out.fm_scale = 1.0;
  } else {
    // The limits cannot carry FM: bisect for the largest admissible fraction alpha of it.
    out.status = AllocationStatus::kLimitHit;
    double lo = 0.0, hi = 1.0;
    PoseVector scaled(n_);
    scaled.setZero();
    solve(scaled, lower_limit_, upper_limit_, u_pref, u);
    DriveVector trial(m_);
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      scaled = mid * FM;
      if (solve(scaled, lower_limit_, upper_limit_, u_pref, trial)) {
        lo = mid;
        u = trial;
      } else {
        hi = mid;
      }
    }
    out.fm_scale = lo;
    // Floating-point safety: the result never leaves the limits.
    u = u.cwiseMax(lower_limit_).cwiseMin(upper_limit_);
  }
  out.torque = u;
  PoseVector residual(n_);
  residual.noalias() = RtT * u;
  residual -= out.fm_scale * FM;
  out.fm_residual = residual.norm();
  return out.status;
}

}  // namespace pgpc
