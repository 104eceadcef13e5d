#include "control/drive_allocation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/QR>

namespace pgpc {

const char* to_string(AllocationStatus status) {
  switch (status) {
    case AllocationStatus::kOk:
      return "ok";
    case AllocationStatus::kSignInfeasible:
      return "sign_infeasible";
    case AllocationStatus::kLimitHit:
      return "limit_hit";
    case AllocationStatus::kSingular:
      return "singular";
    case AllocationStatus::kNonFinite:
      return "non_finite";
    case AllocationStatus::kSkipped:
      return "skipped";
  }
  return "unknown";
}

void DriveAllocator::configure(const RobotModel& model, const AllocationSettings& settings,
                               double Ts) {
  s_ = settings;
  if (!(Ts > 0.0)) throw std::invalid_argument("allocation: Ts must be > 0");
  if (!(s_.max_preload_step >= 0.0)) {
    throw std::invalid_argument("allocation.max_preload_step: must be >= 0");
  }
  if (!(s_.preload_relaxation > 0.0)) {
    throw std::invalid_argument("allocation.preload_relaxation: must be > 0");
  }
  // u_pref = (1 - Ts / T) u_prev: the preload relaxes toward the minimum norm with time constant T.
  preference_factor_ = s_.prefer_previous ? std::max(0.0, 1.0 - Ts / s_.preload_relaxation) : 0.0;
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
  for (int i = 0; i < m_; ++i)
    tau_max_(i) = model.description().arms[static_cast<std::size_t>(i)].torque_limit;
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
  lower_trial_.setZero(m_);
  upper_trial_.setZero(m_);
  preload_.setZero(m_);
  particular_.setZero(m_);
  has_preload_ = false;
}

void DriveAllocator::margin_bounds(double margin, DriveVector& lower,
                                   DriveVector& upper) const noexcept {
  lower = lower_limit_;
  upper = upper_limit_;
  for (int i = 0; i < m_; ++i) {
    if (s_.signs(i) > 0) {
      lower(i) = std::min(std::max(margin, lower_limit_(i)), upper_limit_(i));
    } else {
      upper(i) = std::max(std::min(-margin, upper_limit_(i)), lower_limit_(i));
    }
  }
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
                           const DriveVector& upper,
                           const Eigen::Ref<const Eigen::VectorXd>& u_pref, bool rate,
                           DriveVector& u) noexcept {
  // v_p = Q1 R1^{-T} FM.
  PoseVector y = FM;
  R1_.transpose().triangularView<Eigen::Lower>().solveInPlace(y);
  DriveVector v(m_);
  v.noalias() = Q_.leftCols(n_) * y;
  particular_ = v;
  const int k = m_ - n_;
  QpVector z0(k), z(k);
  const auto N = Q_.rightCols(k);
  const DriveVector v_pref = u_pref.cwiseProduct(sqrt_w_);
  z0.noalias() = N.transpose() * v_pref;
  // Bounds lower <= (v_p + N z) / sqrt_w <= upper as rows of A z >= b; with the rate bound also
  // p_prev - d <= N z <= p_prev + d (the preload, whitened).
  const bool with_rate = rate && has_preload_ && s_.max_preload_step > 0.0;
  const int rows = with_rate ? 4 * m_ : 2 * m_;
  QpConstraintMatrix A(rows, k);
  QpBounds b(rows);
  for (int i = 0; i < m_; ++i) {
    A.row(2 * i) = N.row(i);
    b(2 * i) = lower(i) * sqrt_w_(i) - v(i);
    A.row(2 * i + 1) = -N.row(i);
    b(2 * i + 1) = v(i) - upper(i) * sqrt_w_(i);
    if (with_rate) {
      const double d = s_.max_preload_step * sqrt_w_(i);
      A.row(2 * m_ + 2 * i) = N.row(i);
      b(2 * m_ + 2 * i) = preload_(i) - d;
      A.row(2 * m_ + 2 * i + 1) = -N.row(i);
      b(2 * m_ + 2 * i + 1) = -(preload_(i) + d);
    }
  }
  const QpStatus status = solve_projection_qp(z0, A, b, z, 1e-12);
  if (k > 0) v.noalias() += N * z;
  u = v.cwiseQuotient(sqrt_w_);
  return status == QpStatus::kOptimal;
}

bool DriveAllocator::allocate_within_limits(const Eigen::Ref<const Eigen::VectorXd>& FM,
                                            const Eigen::Ref<const Eigen::VectorXd>& u_pref,
                                            AllocationResult& out, DriveVector& u) noexcept {
  // Every margin, with the preload's rate bound or, where the margins need a faster preload,
  // without it.
  for (const bool rate : {true, false}) {
    if (!rate && s_.rate_before_margins) break;
    if (solve(FM, lower_sign_, upper_sign_, u_pref, rate, u)) {
      out.status = AllocationStatus::kOk;
      return true;
    }
    if (!s_.antibacklash) return false;  // no margins: the limits alone failed
  }
  // Not every margin can hold: the largest smallest margin, the rate bound kept where the
  // limits allow it (so that the margin is given up as a ramp).
  for (const bool rate : {true, false}) {
    if (solve(FM, lower_limit_, upper_limit_, u_pref, rate, u)) {
      largest_margin(FM, u_pref, rate, u);
      out.status = AllocationStatus::kSignInfeasible;
      return true;
    }
  }
  return false;
}

void DriveAllocator::largest_margin(const Eigen::Ref<const Eigen::VectorXd>& FM,
                                    const Eigen::Ref<const Eigen::VectorXd>& u_pref, bool rate,
                                    DriveVector& u) noexcept {
  // Not every margin holds: the largest smallest margin t*, by bisection between a margin the
  // limits admit (the smallest margin of the solution just found) and tau_min (not admitted).
  double lo = (s_.signs.head(m_).cwiseProduct(u)).minCoeff(), hi = s_.tau_min;
  DriveVector trial(m_);
  for (int it = 0; it < 40 && hi - lo > 1e-9 * (1.0 + std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    margin_bounds(mid, lower_trial_, upper_trial_);
    if (solve(FM, lower_trial_, upper_trial_, u_pref, rate, trial)) {
      lo = mid;
      u = trial;
    } else {
      hi = mid;
    }
  }
  margin_bounds(lo, lower_trial_, upper_trial_);
  if (solve(FM, lower_trial_, upper_trial_, u_pref, rate, trial)) u = trial;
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
  out.lost_sign = 0;
  if (allocate_within_limits(FM, u_pref, out, u)) {
    out.fm_scale = 1.0;
  } else {
    // The limits cannot carry FM: bisect for the largest admissible fraction alpha of it.
    out.status = AllocationStatus::kLimitHit;
    double lo = 0.0, hi = 1.0;
    PoseVector scaled(n_);
    scaled.setZero();
    solve(scaled, lower_limit_, upper_limit_, u_pref, false, u);
    DriveVector trial(m_);
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      scaled = mid * FM;
      if (solve(scaled, lower_limit_, upper_limit_, u_pref, false, trial)) {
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
  if (s_.antibacklash) {
    out.min_margin = s_.signs.head(m_).cwiseProduct(u).minCoeff();
    for (int i = 0; i < m_; ++i) {
      if (s_.signs(i) * u(i) < s_.tau_min - 1e-9 * (1.0 + s_.tau_min)) out.lost_sign |= 1u << i;
    }
  }
  // The preload of this sample, for the next one's rate bound (whitened, as the QP works).
  {
    PoseVector y = out.fm_scale * FM;
    R1_.transpose().triangularView<Eigen::Lower>().solveInPlace(y);
    particular_.noalias() = Q_.leftCols(n_) * y;
    preload_ = u.cwiseProduct(sqrt_w_) - particular_;
    has_preload_ = true;
  }
  out.torque = u;
  PoseVector residual(n_);
  residual.noalias() = RtT * u;
  residual -= out.fm_scale * FM;
  out.fm_residual = residual.norm();
  return out.status;
}

}  // namespace pgpc
