#include "control/small_qp.hpp"

#include <limits>

#include <Eigen/Cholesky>

namespace pgpc {

QpStatus solve_projection_qp(const Eigen::Ref<const Eigen::VectorXd>& z0,
                             const QpConstraintMatrix& A, const QpBounds& b,
                             Eigen::Ref<Eigen::VectorXd> z, double tolerance) noexcept {
  using ActiveNormals =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxQpVariables, kMaxQpVariables>;
  const int k = static_cast<int>(z0.size());
  const int p = static_cast<int>(A.rows());
  z = z0;
  if (k == 0) {
    for (int i = 0; i < p; ++i) {
      if (b(i) > tolerance) return QpStatus::kInfeasible;
    }
    return QpStatus::kOptimal;
  }
  // Active set: at most k linearly independent constraints (the method keeps them so).
  int active[kMaxQpVariables];
  double multiplier[kMaxQpVariables];
  int n_active = 0;
  ActiveNormals N(k, 0), gram(0, 0);
  QpVector d(k), r(0);
  const double scale = 1.0 + b.cwiseAbs().maxCoeff();

  for (int iteration = 0; iteration < 8 * (p + 1); ++iteration) {
    // Most violated constraint.
    int worst = -1;
    double worst_slack = -tolerance * scale;
    for (int i = 0; i < p; ++i) {
      bool is_active = false;
      for (int j = 0; j < n_active; ++j) is_active = is_active || active[j] == i;
      if (is_active) continue;
      const double slack = A.row(i).dot(z) - b(i);
      if (slack < worst_slack) {
        worst_slack = slack;
        worst = i;
      }
    }
    if (worst < 0) return QpStatus::kOptimal;

    double added_multiplier = 0.0;
    const auto a_p = A.row(worst).transpose();
    for (int inner = 0; inner <= k + 1; ++inner) {
      // Primal direction d: a_p projected onto the null space of the active normals;
      // dual direction r: the active normals' coefficients of a_p.
      N.resize(k, n_active);
      for (int j = 0; j < n_active; ++j) N.col(j) = A.row(active[j]).transpose();
      r.resize(n_active);
      d = a_p;
      if (n_active > 0) {
        gram.resize(n_active, n_active);
        gram.noalias() = N.transpose() * N;
        r.noalias() = N.transpose() * a_p;
        Eigen::LDLT<ActiveNormals> ldlt(gram);
        ldlt.solveInPlace(r);
        d.noalias() -= N * r;
      }
      // Largest dual step that keeps the active multipliers >= 0.
      double t_dual = std::numeric_limits<double>::infinity();
      int drop = -1;
      for (int j = 0; j < n_active; ++j) {
        if (r(j) > 1e-14 && multiplier[j] / r(j) < t_dual) {
          t_dual = multiplier[j] / r(j);
          drop = j;
        }
      }
      const double slack = a_p.dot(z) - b(worst);
      const double dd = d.dot(a_p);
      const bool dependent = dd <= 1e-14 * a_p.squaredNorm();
      if (dependent && drop < 0) return QpStatus::kInfeasible;
      const double t_full = dependent ? std::numeric_limits<double>::infinity() : -slack / dd;
      const double t = std::min(t_dual, t_full);
      if (!dependent) z += t * d;
      for (int j = 0; j < n_active; ++j) multiplier[j] -= t * r(j);
      added_multiplier += t;
      if (t_full <= t_dual) {
        active[n_active] = worst;
        multiplier[n_active] = added_multiplier;
        ++n_active;
        break;
      }
      // Partial step: drop the blocking constraint and try again with the same one.
      for (int j = drop; j + 1 < n_active; ++j) {
        active[j] = active[j + 1];
        multiplier[j] = multiplier[j + 1];
      }
      --n_active;
    }
  }
  return QpStatus::kIterationLimit;
}

}  // namespace pgpc
