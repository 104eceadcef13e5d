#include "robot/robot_model.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace pgpc {
namespace {

inline Eigen::Vector2d unit(double a) { return {std::cos(a), std::sin(a)}; }
/// d e(a) / da
inline Eigen::Vector2d unit_perp(double a) { return {-std::sin(a), std::cos(a)}; }
inline Eigen::Vector2d rotate(double phi, const Eigen::Vector2d& v) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
inline Eigen::Vector2d perp(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }

void require(bool ok, const RobotDescription& d, const std::string& what) {
  if (!ok) throw std::invalid_argument(d.source + ": " + what);
}

}  // namespace

RobotModel::RobotModel(RobotDescription description)
    : d_(std::move(description)), n_(d_.dof()), m_(d_.arm_count()) {
  require(m_ >= n_, d_, "arms: need at least as many drives as DOF, got " + std::to_string(m_));
  require(m_ <= kMaxArms, d_, "arms: at most " + std::to_string(kMaxArms) + " supported");
  require(m_ >= 2, d_, "arms: a planar parallel robot needs at least two arms");
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    const std::string at = "arms[" + std::to_string(i) + "].";
    require(a.l1 > 0 && a.l2 > 0, d_, at + "l1, l2: must be > 0");
    require(a.m1 >= 0 && a.m2 >= 0 && a.I1 >= 0 && a.I2 >= 0, d_, at + "masses and inertias: >= 0");
    require(a.elbow == 1 || a.elbow == -1, d_, at + "elbow: must be +1 or -1");
    require(a.gear_ratio > 0, d_, at + "gear_ratio: must be > 0");
    require(a.torque_limit > 0, d_, at + "torque_limit: must be > 0");
  }
  require(d_.platform.mass > 0, d_, "platform.mass: must be > 0");
  require(d_.platform.kind == PlatformKind::kPoint || d_.platform.inertia > 0, d_,
          "platform.inertia: must be > 0 for a rigid platform");
  T_.setZero(coordinate_count(), m_);
  for (int i = 0; i < m_; ++i) T_(q1_index(i), i) = 1.0;
}

Eigen::Vector2d RobotModel::attachment_point(const Eigen::Ref<const Eigen::VectorXd>& x,
                                             int arm) const {
  const Eigen::Vector2d p_WP = x.head<2>();
  if (n_ == 2) return p_WP;
  return p_WP + rotate(x(2), d_.arms[static_cast<std::size_t>(arm)].p_PC);
}

Eigen::Vector2d RobotModel::elbow_point(double q1, int arm) const {
  const ArmDescription& a = d_.arms[static_cast<std::size_t>(arm)];
  return a.p_WA + a.l1 * unit(q1);
}

void RobotModel::attachment_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, int arm,
                                     Eigen::Ref<Eigen::MatrixXd> J) const noexcept {
  J.leftCols<2>().setIdentity();
  if (n_ == 3) J.col(2) = perp(rotate(x(2), d_.arms[static_cast<std::size_t>(arm)].p_PC));
}

bool RobotModel::inverse_kinematics(const Eigen::Ref<const Eigen::VectorXd>& x,
                                    Eigen::Ref<Eigen::VectorXd> q1,
                                    Eigen::Ref<Eigen::VectorXd> q2) const noexcept {
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    const Eigen::Vector2d p_AC = attachment_point(x, i) - a.p_WA;
    const double r = p_AC.norm();
    if (!(r > 0.0)) return false;
    // Law of cosines at A: angle between A->C and A->B.
    const double c = (a.l1 * a.l1 + r * r - a.l2 * a.l2) / (2.0 * a.l1 * r);
    if (!(c >= -1.0 && c <= 1.0)) return false;
    const double base = std::atan2(p_AC.y(), p_AC.x());
    q1(i) = base + a.elbow * std::acos(c);
    const Eigen::Vector2d p_BC = p_AC - a.l1 * unit(q1(i));
    q2(i) = std::atan2(p_BC.y(), p_BC.x());
  }
  return true;
}

bool RobotModel::physical_coordinates(const Eigen::Ref<const Eigen::VectorXd>& x,
                                      Eigen::Ref<Eigen::VectorXd> s) const noexcept {
  s.head(n_) = x;
  return inverse_kinematics(x, s.segment(n_, m_), s.segment(n_ + m_, m_));
}

double RobotModel::forward_kinematics(const Eigen::Ref<const Eigen::VectorXd>& q1,
                                      Eigen::Ref<Eigen::VectorXd> x,
                                      int max_iterations) const noexcept {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArms, kMaxDof> J(m_, n_);
  DriveVector residual(m_);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, 2> dC(2, n_);
  Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> dC_t(2, n_);
  Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArms, kMaxDof>>
      qr(m_, n_);
  PoseVector step(n_);
  for (int it = 0; it < max_iterations; ++it) {
    for (int i = 0; i < m_; ++i) {
      const Eigen::Vector2d p_BC = attachment_point(x, i) - elbow_point(q1(i), i);
      const double len = p_BC.norm();
      residual(i) = len - d_.arms[static_cast<std::size_t>(i)].l2;
      attachment_jacobian(x, i, dC_t);
      J.row(i).noalias() = (p_BC / len).transpose() * dC_t;
    }
    qr.compute(J);
    step.noalias() = qr.solve(residual);
    x -= step;
    if (!step.allFinite()) return std::numeric_limits<double>::quiet_NaN();
    if (step.norm() < 1e-14 * (1.0 + x.norm())) {
      for (int i = 0; i < m_; ++i) {
        residual(i) = (attachment_point(x, i) - elbow_point(q1(i), i)).norm() -
                      d_.arms[static_cast<std::size_t>(i)].l2;
      }
      return residual.norm();
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

void RobotModel::constraints(const Eigen::Ref<const Eigen::VectorXd>& s,
                             Eigen::Ref<Eigen::VectorXd> f) const noexcept {
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    f.segment<2>(2 * i) = a.p_WA + a.l1 * unit(s(q1_index(i))) + a.l2 * unit(s(q2_index(i))) -
                          attachment_point(s.head(n_), i);
  }
}

void RobotModel::constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& s,
                                     Eigen::Ref<Eigen::MatrixXd> Phi_s) const noexcept {
  Phi_s.setZero();
  Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> dC(2, n_);
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    attachment_jacobian(s.head(n_), i, dC);
    Phi_s.block(2 * i, 0, 2, n_) = -dC;
    Phi_s.block<2, 1>(2 * i, q1_index(i)) = a.l1 * unit_perp(s(q1_index(i)));
    Phi_s.block<2, 1>(2 * i, q2_index(i)) = a.l2 * unit_perp(s(q2_index(i)));
  }
}

void RobotModel::constraint_rate_product(const Eigen::Ref<const Eigen::VectorXd>& s,
                                         const Eigen::Ref<const Eigen::VectorXd>& ds,
                                         Eigen::Ref<Eigen::VectorXd> out) const noexcept {
  // d/dt of Phi_s times s': the second derivative of e(a) is -e(a), of Rot(phi) is -Rot(phi).
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    const double dq1 = ds(q1_index(i)), dq2 = ds(q2_index(i));
    Eigen::Vector2d v =
        -a.l1 * dq1 * dq1 * unit(s(q1_index(i))) - a.l2 * dq2 * dq2 * unit(s(q2_index(i)));
    if (n_ == 3) v += ds(2) * ds(2) * rotate(s(2), a.p_PC);
    out.segment<2>(2 * i) = v;
  }
}

void RobotModel::mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& s,
                             Eigen::Ref<Eigen::MatrixXd> M) const noexcept {
  M.setZero();
  M(0, 0) = M(1, 1) = d_.platform.mass;
  if (n_ == 3) M(2, 2) = d_.platform.inertia;
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    const int j1 = q1_index(i), j2 = q2_index(i);
    // Proximal link about A; distal link with its centre of mass at B + r2 e(q2).
    M(j1, j1) = a.I1 + a.m1 * a.r1 * a.r1 + a.m2 * a.l1 * a.l1;
    M(j2, j2) = a.I2 + a.m2 * a.r2 * a.r2;
    M(j1, j2) = M(j2, j1) = a.m2 * a.l1 * a.r2 * std::cos(s(j1) - s(j2));
  }
}

void RobotModel::right_side(const Eigen::Ref<const Eigen::VectorXd>& s,
                            const Eigen::Ref<const Eigen::VectorXd>& ds,
                            Eigen::Ref<Eigen::VectorXd> g) const noexcept {
  g.setZero();
  const Eigen::Vector2d& gv = d_.gravity;
  g.head<2>() = d_.platform.mass * gv;
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    const int j1 = q1_index(i), j2 = q2_index(i);
    const double q1 = s(j1), q2 = s(j2), dq1 = ds(j1), dq2 = ds(j2);
    const double c = a.m2 * a.l1 * a.r2 * std::sin(q1 - q2);
    // Lagrange's equations of T = 1/2 M11 dq1^2 + M12(q1 - q2) dq1 dq2 + 1/2 M22 dq2^2.
    g(j1) = -c * dq2 * dq2 + (a.m1 * a.r1 + a.m2 * a.l1) * gv.dot(unit_perp(q1));
    g(j2) = c * dq1 * dq1 + a.m2 * a.r2 * gv.dot(unit_perp(q2));
  }
}

void RobotModel::block_terms(const Eigen::Ref<const Eigen::VectorXd>& s,
                             const Eigen::Ref<const Eigen::VectorXd>& ds,
                             BlockTerms& out) const noexcept {
  fill_blocks(s, &ds, out);
}

void RobotModel::constraint_blocks(const Eigen::Ref<const Eigen::VectorXd>& s,
                                   BlockTerms& out) const noexcept {
  fill_blocks(s, nullptr, out);
}

void RobotModel::fill_blocks(const Eigen::Ref<const Eigen::VectorXd>& s,
                             const Eigen::Ref<const Eigen::VectorXd>* ds,
                             BlockTerms& out) const noexcept {
  // The formulas of constraints(), constraint_jacobian(), mass_matrix(), right_side() and
  // constraint_rate_product(), arm by arm, with e(q1), e(q2) and Rot(phi) evaluated once:
  // cos(q1 - q2) = e(q1) . e(q2), sin(q1 - q2) = e(q2) x e(q1).
  const Eigen::Vector2d p_WP = s.head<2>();
  const double cos_phi = n_ == 3 ? std::cos(s(2)) : 1.0;
  const double sin_phi = n_ == 3 ? std::sin(s(2)) : 0.0;
  const Eigen::Vector2d& gv = d_.gravity;
  if (ds != nullptr) {
    out.M_x.setZero();
    out.g_x.setZero();
    out.M_x.head<2>().setConstant(d_.platform.mass);
    if (n_ == 3) out.M_x(2) = d_.platform.inertia;
    out.g_x.head<2>() = d_.platform.mass * gv;
  }
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    ArmTerms& t = out.arms[static_cast<std::size_t>(i)];
    const int j1 = q1_index(i), j2 = q2_index(i);
    const Eigen::Vector2d e1 = unit(s(j1)), e2 = unit(s(j2));
    // p_PC_i in W (a point platform has none).
    Eigen::Vector2d p_PC_W = Eigen::Vector2d::Zero();
    if (n_ == 3) {
      p_PC_W = {cos_phi * a.p_PC.x() - sin_phi * a.p_PC.y(),
                sin_phi * a.p_PC.x() + cos_phi * a.p_PC.y()};
    }
    t.f = a.p_WA + a.l1 * e1 + a.l2 * e2 - (p_WP + p_PC_W);
    t.Phi_x.setZero();
    t.Phi_x.leftCols<2>() = -Eigen::Matrix2d::Identity();
    if (n_ == 3) t.Phi_x.col(2) = -perp(p_PC_W);
    t.Phi_q.col(0) = a.l1 * perp(e1);
    t.Phi_q.col(1) = a.l2 * perp(e2);
    if (ds == nullptr) continue;

    const double dq1 = (*ds)(j1), dq2 = (*ds)(j2);
    const double coupling = a.m2 * a.l1 * a.r2;
    const double cos_12 = e1.dot(e2), sin_12 = e2.x() * e1.y() - e2.y() * e1.x();
    t.M(0, 0) = a.I1 + a.m1 * a.r1 * a.r1 + a.m2 * a.l1 * a.l1;
    t.M(1, 1) = a.I2 + a.m2 * a.r2 * a.r2;
    t.M(0, 1) = t.M(1, 0) = coupling * cos_12;
    const double c = coupling * sin_12;
    t.g(0) = -c * dq2 * dq2 + (a.m1 * a.r1 + a.m2 * a.l1) * gv.dot(perp(e1));
    t.g(1) = c * dq1 * dq1 + a.m2 * a.r2 * gv.dot(perp(e2));
    t.rate_product = -a.l1 * dq1 * dq1 * e1 - a.l2 * dq2 * dq2 * e2;
    if (n_ == 3) t.rate_product += (*ds)(2) * (*ds)(2) * p_PC_W;
  }
}

double RobotModel::kinetic_energy(const Eigen::Ref<const Eigen::VectorXd>& s,
                                  const Eigen::Ref<const Eigen::VectorXd>& ds) const noexcept {
  MassMatrix M(coordinate_count(), coordinate_count());
  mass_matrix(s, M);
  return 0.5 * ds.dot(M * ds);
}

double RobotModel::potential_energy(const Eigen::Ref<const Eigen::VectorXd>& s) const noexcept {
  const Eigen::Vector2d& gv = d_.gravity;
  double V = -d_.platform.mass * gv.dot(s.head<2>());
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    const Eigen::Vector2d e1 = unit(s(q1_index(i))), e2 = unit(s(q2_index(i)));
    V -= a.m1 * gv.dot(a.p_WA + a.r1 * e1);
    V -= a.m2 * gv.dot(a.p_WA + a.l1 * e1 + a.r2 * e2);
  }
  return V;
}

bool RobotModel::null_space_basis(const Eigen::Ref<const Eigen::VectorXd>& s,
                                  Eigen::Ref<Eigen::MatrixXd> R) const noexcept {
  // Phi_q is block diagonal (one 2x2 block per arm), so R_q = Phi_q^{-1} dC/dx arm by arm.
  R.setZero();
  R.topRows(n_).setIdentity();
  Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> dC(2, n_);
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    Eigen::Matrix2d Phi_q;
    Phi_q.col(0) = a.l1 * unit_perp(s(q1_index(i)));
    Phi_q.col(1) = a.l2 * unit_perp(s(q2_index(i)));
    const double det = Phi_q.determinant();
    if (!(std::abs(det) > 1e-12 * a.l1 * a.l2)) return false;
    attachment_jacobian(s.head(n_), i, dC);
    const Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> Rq = Phi_q.inverse() * dC;
    R.row(q1_index(i)) = Rq.row(0);
    R.row(q2_index(i)) = Rq.row(1);
  }
  return true;
}

void RobotModel::null_space_basis_rate(const Eigen::Ref<const Eigen::VectorXd>& s,
                                       const Eigen::Ref<const Eigen::MatrixXd>& R,
                                       const Eigen::Ref<const Eigen::VectorXd>& dx,
                                       Eigen::Ref<Eigen::MatrixXd> dR) const noexcept {
  // From Phi_q R_q = dC/dx:  R_q' = Phi_q^{-1} ((dC/dx)' - Phi_q' R_q), with q' = R_q x'.
  dR.setZero();
  Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> rhs(2, n_);
  for (int i = 0; i < m_; ++i) {
    const ArmDescription& a = d_.arms[static_cast<std::size_t>(i)];
    const int j1 = q1_index(i), j2 = q2_index(i);
    const double dq1 = R.row(j1).dot(dx), dq2 = R.row(j2).dot(dx);
    Eigen::Matrix2d Phi_q, dPhi_q;
    Phi_q.col(0) = a.l1 * unit_perp(s(j1));
    Phi_q.col(1) = a.l2 * unit_perp(s(j2));
    dPhi_q.col(0) = -a.l1 * dq1 * unit(s(j1));
    dPhi_q.col(1) = -a.l2 * dq2 * unit(s(j2));
    rhs.setZero();
    if (n_ == 3) rhs.col(2) = -dx(2) * rotate(s(2), a.p_PC);
    Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> Rq(2, n_);
    Rq.row(0) = R.row(j1);
    Rq.row(1) = R.row(j2);
    rhs.noalias() -= dPhi_q * Rq;
    const Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> dRq = Phi_q.inverse() * rhs;
    dR.row(j1) = dRq.row(0);
    dR.row(j2) = dRq.row(1);
  }
}

SingularityMeasure RobotModel::singularity(
    const Eigen::Ref<const Eigen::VectorXd>& s,
    const Eigen::Ref<const Eigen::MatrixXd>& R) const noexcept {
  SingularityMeasure out;
  out.leg = 1.0;
  for (int i = 0; i < m_; ++i) {
    out.leg = std::min(out.leg, std::abs(std::sin(s(q2_index(i)) - s(q1_index(i)))));
  }
  DriveJacobian S = R.middleRows(n_, m_);
  S.leftCols<2>() *= d_.characteristic_length;
  Eigen::JacobiSVD<DriveJacobian> svd(S);
  const auto& sv = svd.singularValues();
  out.actuation = sv(0) > 0.0 ? sv(sv.size() - 1) / sv(0) : 0.0;
  return out;
}

bool RobotModel::singularity_at(const Eigen::Ref<const Eigen::VectorXd>& x,
                                SingularityMeasure& out) const noexcept {
  CoordinateVector s(coordinate_count());
  NullSpaceBasis R(coordinate_count(), n_);
  if (!physical_coordinates(x, s)) return false;
  if (!null_space_basis(s, R)) {
    out = SingularityMeasure{};
    return true;
  }
  out = singularity(s, R);
  return true;
}

void RobotModel::resize(ReducedTerms& t) const {
  const int ns = coordinate_count();
  t.s.resize(ns);
  t.ds.resize(ns);
  t.R.resize(ns, n_);
  t.dR.resize(ns, n_);
  t.M.resize(ns, ns);
  t.g.resize(ns);
  t.Mr.resize(n_, n_);
  t.h.resize(n_);
  t.Rg.resize(n_);
  t.RtT.resize(n_, m_);
}

bool RobotModel::reduced_terms(const Eigen::Ref<const Eigen::VectorXd>& x,
                               const Eigen::Ref<const Eigen::VectorXd>& dx,
                               ReducedTerms& t) const noexcept {
  if (!physical_coordinates(x, t.s)) return false;
  if (!null_space_basis(t.s, t.R)) return false;
  t.ds.noalias() = t.R * dx;
  null_space_basis_rate(t.s, t.R, dx, t.dR);
  mass_matrix(t.s, t.M);
  right_side(t.s, t.ds, t.g);
  t.Mr.noalias() = t.R.transpose() * t.M * t.R;
  t.h.noalias() = t.R.transpose() * (t.M * (t.dR * dx));
  t.Rg.noalias() = t.R.transpose() * t.g;
  t.RtT = t.R.middleRows(n_, m_).transpose();
  t.Mr_llt.compute(t.Mr);
  return t.Mr_llt.info() == Eigen::Success;
}

void RobotModel::reduced_acceleration(const ReducedTerms& t,
                                      const Eigen::Ref<const Eigen::VectorXd>& FM,
                                      Eigen::Ref<Eigen::VectorXd> ddx) const noexcept {
  ddx = t.Rg - t.h + FM;
  t.Mr_llt.solveInPlace(ddx);
}

namespace {

/// Exact derivatives of the reduced ODE (2) (issue 14), arm by arm, for n = N (2 or 3) on
/// fixed-size types.
///
/// Implicit form. At a fixed acceleration x'' = a, (2) is the residual
///   r(x, x'; a) = R^T g - R^T M R' x' + FM + R^T T tau - R^T M R a = 0,
/// so dx''/dX = (R^T M R)^{-1} dr/dX, X = [x, x'] (implicit function theorem; the Cholesky
/// factor is the one reduced_terms() made). The platform's rows of R are I and its mass and
/// gravity terms are constant, so r varies with X only through the arms:
///   r = FM - M_P a + g_P + sum_i R_i^T w_i,   w_i = g_i + [tau_i; 0] - M_i q_i'',
/// where, for arm i, q_i = [q1_i, q2_i] [rad], R_i (2 x n) are its two rows of R, M_i and g_i its
/// 2 x 2 block of M and its two entries of g in (1), and q_i'' = R_i a + R_i' x' by (3).
/// w_i [N m] is the part of the arm's joint forces its inertia does not take: the constraint
/// reaction Phi_q^T mu of (1).
///
/// Kinematics of arm i, in W, with e(q) = [cos q, sin q], e^perp(q) = de/dq, phi = x_3 and
/// p = Rot(phi) p_PC [m] (the attachment point C from the platform centre P, in W):
///   Phi_q = [l1 e^perp(q1), l2 e^perp(q2)],   Phi_q R_i = dC/dx,   q_i' = R_i x',
///   Phi_q q_i'' = dC/dx a + b,   b = l1 q1'^2 e(q1) + l2 q2'^2 e(q2) - phi'^2 p.
/// Differentiated along x at fixed x' and a (q moving with R_i, q' with dq'/dx):
///   dq'/dx   = Phi_q^{-1} [l1 q1' e(q1) R_i,1 + l2 q2' e(q2) R_i,2 - phi' p e_phi],
///   dq''/dx  = Phi_q^{-1} [l1 e(q1) (2 q1' dq1'/dx + q1'' R_i,1) + l1 q1'^2 e^perp(q1) R_i,1
///                          + (the same with q2, l2, row 2) - (a_phi p + phi'^2 p^perp) e_phi],
///   dq''/dx' = 2 dq'/dx,
/// where R_i,k is row k of R_i and e_phi the unit row that picks phi out of x; the phi terms
/// vanish for a point platform (dC/dx = I). The derivative of R_i^T along x, applied to w_i,
/// is symmetric (from d(Phi_q R_i) = d(dC/dx) and d^2 C / dphi^2 = -p); with omega =
/// Phi_q^{-T} w_i,
///   [(dR_i/dx_1)^T w_i ... (dR_i/dx_n)^T w_i]
///       = R_i^T diag(l1 omega.e(q1), l2 omega.e(q2)) R_i - (omega.p) e_phi^T e_phi.
/// M_i varies through M12 = c cos(q1 - q2), c = m2 l1 r2 (so dM12/dx = -S (R_i,1 - R_i,2),
/// S = c sin(q1 - q2)), and g_i through its centrifugal terms g1 = -S q2'^2, g2 = S q1'^2 and its
/// gravity terms k1 gv.e^perp(q1), k2 gv.e^perp(q2) (k1 = m1 r1 + m2 l1, k2 = m2 r2). Altogether
///   dr/dx  = sum_i (dR_i/dx)^T w_i
///            + R_i^T (dg_i/dq R_i + dg_i/dq' dq'/dx - dM_i/dx q_i'' - M_i dq''/dx),
///   dr/dx' = sum_i R_i^T (dg_i/dq' R_i - 2 M_i dq'/dx):
/// a few 2 x n products per arm and one solve with 2n right-hand sides, where central
/// differences take 2 (2n) more evaluations of (2).
template <int N>
void reduced_acceleration_derivatives_fixed(const RobotModel& model, const ReducedTerms& t,
                                            const Eigen::Ref<const Eigen::VectorXd>& ddx_in,
                                            const Eigen::Ref<const Eigen::VectorXd>& drive_torque,
                                            Eigen::Ref<Eigen::MatrixXd> d_ddx_d_x,
                                            Eigen::Ref<Eigen::MatrixXd> d_ddx_d_dx) noexcept {
  using ArmRows = Eigen::Matrix<double, 2, N>;  // one arm's two rows of R, and their derivatives
  constexpr bool kRigid = N == 3;
  const RobotDescription& d = model.description();
  const Eigen::Matrix<double, N, 1> dx = t.ds.template head<N>();  // R_x = I: s' starts with x'
  const Eigen::Matrix<double, N, 1> ddx = ddx_in;
  const double dphi = kRigid ? dx(N - 1) : 0.0, ddphi = kRigid ? ddx(N - 1) : 0.0;
  const double cos_phi = kRigid ? std::cos(t.s(N - 1)) : 1.0;
  const double sin_phi = kRigid ? std::sin(t.s(N - 1)) : 0.0;
  const Eigen::Vector2d& gv = d.gravity;
  Eigen::Matrix<double, N, 2 * N> dr = Eigen::Matrix<double, N, 2 * N>::Zero();
  ArmRows R_i, dq_dx, ddq_dx, rhs, dw;
  for (int i = 0; i < model.arm_count(); ++i) {
    const ArmDescription& a = d.arms[static_cast<std::size_t>(i)];
    const int j1 = model.q1_index(i), j2 = model.q2_index(i);
    const double dq1 = t.ds(j1), dq2 = t.ds(j2);
    const Eigen::Vector2d e1 = unit(t.s(j1)), e2 = unit(t.s(j2)), e1_perp = perp(e1),
                          e2_perp = perp(e2);
    const Eigen::Vector2d p_PC_W(cos_phi * a.p_PC.x() - sin_phi * a.p_PC.y(),
                                 sin_phi * a.p_PC.x() + cos_phi * a.p_PC.y());
    Eigen::Matrix2d Phi_q;
    Phi_q.col(0) = a.l1 * e1_perp;
    Phi_q.col(1) = a.l2 * e2_perp;
    const Eigen::Matrix2d Phi_q_inv = Phi_q.inverse();  // regular: reduced_terms() succeeded
    R_i.row(0) = t.R.row(j1).template head<N>();
    R_i.row(1) = t.R.row(j2).template head<N>();
    const Eigen::Vector2d ddq =
        R_i * ddx + Eigen::Vector2d(t.dR.row(j1).template head<N>().dot(dx),
                                    t.dR.row(j2).template head<N>().dot(dx));

    // The arm's mass matrix and right side of (1), as mass_matrix() and right_side() form them:
    // M12 = c cos(q1 - q2), S = c sin(q1 - q2), c = m2 l1 r2.
    Eigen::Matrix2d M_i;
    M_i << t.M(j1, j1), t.M(j1, j2), t.M(j2, j1), t.M(j2, j2);
    const double C = t.M(j1, j2);
    const double S = a.m2 * a.l1 * a.r2 * (e1.y() * e2.x() - e1.x() * e2.y());
    const double k1 = a.m1 * a.r1 + a.m2 * a.l1, k2 = a.m2 * a.r2;
    Eigen::Matrix2d dg_dq, dg_ddq;
    dg_dq << -C * dq2 * dq2 - k1 * gv.dot(e1), C * dq2 * dq2,  //
        C * dq1 * dq1, -C * dq1 * dq1 - k2 * gv.dot(e2);
    dg_ddq << 0.0, -2.0 * S * dq2,  //
        2.0 * S * dq1, 0.0;
    const double tau = drive_torque.size() > 0 ? drive_torque(i) : 0.0;
    const Eigen::Vector2d w = Eigen::Vector2d(t.g(j1) + tau, t.g(j2)) - M_i * ddq;
    const Eigen::Vector2d omega = Phi_q_inv.transpose() * w;

    // (dR_i/dx)^T w_i, symmetric.
    const Eigen::Vector2d curvature(a.l1 * omega.dot(e1), a.l2 * omega.dot(e2));
    dr.template leftCols<N>().noalias() += R_i.transpose() * curvature.asDiagonal() * R_i;
    if (kRigid) dr(N - 1, N - 1) -= omega.dot(p_PC_W);

    // dq'/dx and dq''/dx.
    rhs.noalias() = (a.l1 * dq1 * e1) * R_i.row(0) + (a.l2 * dq2 * e2) * R_i.row(1);
    if (kRigid) rhs.col(N - 1) -= dphi * p_PC_W;
    dq_dx.noalias() = Phi_q_inv * rhs;
    rhs.noalias() = (a.l1 * e1) * (2.0 * dq1 * dq_dx.row(0) + ddq(0) * R_i.row(0));
    rhs.noalias() += (a.l2 * e2) * (2.0 * dq2 * dq_dx.row(1) + ddq(1) * R_i.row(1));
    rhs.noalias() += (a.l1 * dq1 * dq1 * e1_perp) * R_i.row(0);
    rhs.noalias() += (a.l2 * dq2 * dq2 * e2_perp) * R_i.row(1);
    if (kRigid) rhs.col(N - 1) -= ddphi * p_PC_W + dphi * dphi * perp(p_PC_W);
    ddq_dx.noalias() = Phi_q_inv * rhs;

    // dw_i/dx, with dM12/dx = -S (R_i,1 - R_i,2).
    dw.noalias() = dg_dq * R_i;
    dw.noalias() += dg_ddq * dq_dx;
    dw.noalias() -= M_i * ddq_dx;
    dw.row(0) += (S * ddq(1)) * (R_i.row(0) - R_i.row(1));
    dw.row(1) += (S * ddq(0)) * (R_i.row(0) - R_i.row(1));
    dr.template leftCols<N>().noalias() += R_i.transpose() * dw;

    // dw_i/dx'.
    dw.noalias() = dg_ddq * R_i;
    dw.noalias() -= 2.0 * M_i * dq_dx;
    dr.template rightCols<N>().noalias() += R_i.transpose() * dw;
  }
  t.Mr_llt.solveInPlace(dr);
  d_ddx_d_x = dr.template leftCols<N>();
  d_ddx_d_dx = dr.template rightCols<N>();
}

}  // namespace

void RobotModel::reduced_acceleration_derivatives(
    const ReducedTerms& t, const Eigen::Ref<const Eigen::VectorXd>& ddx,
    const Eigen::Ref<const Eigen::VectorXd>& drive_torque, Eigen::Ref<Eigen::MatrixXd> d_ddx_d_x,
    Eigen::Ref<Eigen::MatrixXd> d_ddx_d_dx) const noexcept {
  if (n_ == 3) {
    reduced_acceleration_derivatives_fixed<3>(*this, t, ddx, drive_torque, d_ddx_d_x, d_ddx_d_dx);
  } else {
    reduced_acceleration_derivatives_fixed<2>(*this, t, ddx, drive_torque, d_ddx_d_x, d_ddx_d_dx);
  }
}

}  // namespace pgpc
