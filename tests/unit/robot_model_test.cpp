// Kinematics and Jacobians of the robot model: (3), (4), (5) and the DAE terms of (1).

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "config/config_node.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

using test::load_shipped_robot;
using test::test_pose;

class RobotModelTest : public ::testing::TestWithParam<std::string> {
 protected:
  RobotModel model_ = load_shipped_robot(GetParam());

  /// Seeded poses spread over a few centimetres and a few tenths of a radian.
  std::vector<Eigen::VectorXd> poses() const {
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> p(-0.03, 0.03), r(-0.2, 0.2);
    std::vector<Eigen::VectorXd> out;
    for (int i = 0; i < 20; ++i) out.push_back(test_pose(model_, p(rng), p(rng), r(rng)));
    return out;
  }
  Eigen::VectorXd s_of(const Eigen::VectorXd& x) const {
    Eigen::VectorXd s(model_.coordinate_count());
    EXPECT_TRUE(model_.physical_coordinates(x, s));
    return s;
  }
  Eigen::MatrixXd R_of(const Eigen::VectorXd& s) const {
    Eigen::MatrixXd R(model_.coordinate_count(), model_.dof());
    EXPECT_TRUE(model_.null_space_basis(s, R));
    return R;
  }
};

TEST_P(RobotModelTest, InverseKinematicsSatisfiesTheConstraints) {
  for (const auto& x : poses()) {
    Eigen::VectorXd f(2 * model_.arm_count());
    model_.constraints(s_of(x), f);
    EXPECT_LT(f.norm(), 1e-14);
  }
}

TEST_P(RobotModelTest, NullSpaceBasisAnnihilatesConstraintJacobian) {
  for (const auto& x : poses()) {
    const Eigen::VectorXd s = s_of(x);
    Eigen::MatrixXd Phi(2 * model_.arm_count(), model_.coordinate_count());
    model_.constraint_jacobian(s, Phi);
    const Eigen::MatrixXd R = R_of(s);
    EXPECT_LT((Phi * R).norm(), 1e-12 * Phi.norm() * R.norm());
    EXPECT_TRUE(R.topRows(model_.dof()).isIdentity(0.0));  // R_x = I
  }
}

TEST_P(RobotModelTest, ConstraintJacobianMatchesFiniteDifferences) {
  const double h = 1e-6;
  for (const auto& x : poses()) {
    const Eigen::VectorXd s = s_of(x);
    Eigen::MatrixXd Phi(2 * model_.arm_count(), model_.coordinate_count());
    model_.constraint_jacobian(s, Phi);
    Eigen::VectorXd fp(2 * model_.arm_count()), fm(2 * model_.arm_count());
    for (int j = 0; j < model_.coordinate_count(); ++j) {
      Eigen::VectorXd sp = s, sm = s;
      sp(j) += h;
      sm(j) -= h;
      model_.constraints(sp, fp);
      model_.constraints(sm, fm);
      EXPECT_LT(((fp - fm) / (2 * h) - Phi.col(j)).norm(), 1e-8) << "column " << j;
    }
  }
}

// (5): R_q1 is the geometric Jacobian dq1(x)/dx, and the whole R is ds(x)/dx.
TEST_P(RobotModelTest, NullSpaceBasisIsTheGeometricJacobian) {
  const double h = 1e-6;
  for (const auto& x : poses()) {
    const Eigen::MatrixXd R = R_of(s_of(x));
    for (int j = 0; j < model_.dof(); ++j) {
      Eigen::VectorXd xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      const Eigen::VectorXd column = (s_of(xp) - s_of(xm)) / (2 * h);
      EXPECT_LT((column - R.col(j)).norm(), 1e-7 * (1.0 + R.col(j).norm())) << "column " << j;
    }
  }
}

TEST_P(RobotModelTest, NullSpaceBasisRateMatchesFiniteDifferences) {
  const double h = 1e-6;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> v(-0.2, 0.2);
  for (const auto& x : poses()) {
    Eigen::VectorXd dx = test_pose(model_, v(rng), v(rng), v(rng));
    const Eigen::VectorXd s = s_of(x);
    const Eigen::MatrixXd R = R_of(s);
    Eigen::MatrixXd dR(model_.coordinate_count(), model_.dof());
    model_.null_space_basis_rate(s, R, dx, dR);
    const Eigen::MatrixXd fd = (R_of(s_of(x + h * dx)) - R_of(s_of(x - h * dx))) / (2 * h);
    EXPECT_LT((fd - dR).norm(), 1e-6 * (1.0 + dR.norm()));
  }
}

TEST_P(RobotModelTest, ConstraintRateProductMatchesFiniteDifferences) {
  const double h = 1e-6;
  for (const auto& x : poses()) {
    const Eigen::VectorXd dx = test_pose(model_, 0.1, -0.05, 0.3);
    const Eigen::VectorXd s = s_of(x);
    const Eigen::VectorXd ds = R_of(s) * dx;
    const int c = 2 * model_.arm_count(), ns = model_.coordinate_count();
    Eigen::MatrixXd Pp(c, ns), Pm(c, ns);
    model_.constraint_jacobian(s + h * ds, Pp);
    model_.constraint_jacobian(s - h * ds, Pm);
    Eigen::VectorXd expected = (Pp - Pm) / (2 * h) * ds, got(c);
    model_.constraint_rate_product(s, ds, got);
    EXPECT_LT((expected - got).norm(), 1e-7 * (1.0 + got.norm()));
  }
}

// The exact derivatives of x'' of (2) against central differences of (2) itself, at seeded
// poses with non-zero velocities, for a held generalized force and for held drive torques; on
// the shipped (horizontal) robot and on the same robot standing vertically, for the gravity terms.
TEST_P(RobotModelTest, ReducedAccelerationDerivativesMatchCentralDifferences) {
  RobotDescription vertical = model_.description();
  vertical.gravity = Eigen::Vector2d(0.0, -9.81);
  const RobotModel vertical_model(vertical);
  const int n = model_.dof(), m = model_.arm_count();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> v(-0.3, 0.3), w(-2.0, 2.0), f(-0.5, 0.5);
  ReducedTerms terms;
  model_.resize(terms);
  double worst = 0.0;
  for (const RobotModel* model : {static_cast<const RobotModel*>(&model_), &vertical_model}) {
    const auto acceleration = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& dx,
                                  const Eigen::VectorXd& FM, const Eigen::VectorXd& tau) {
      Eigen::VectorXd ddx(n);
      EXPECT_TRUE(model->reduced_terms(x, dx, terms));
      model->reduced_acceleration(terms, FM + terms.RtT * tau, ddx);
      return ddx;
    };
    for (const auto& x : poses()) {
      const Eigen::VectorXd dx = test_pose(model_, v(rng), v(rng), w(rng));
      for (const bool drive_torques : {false, true}) {
        Eigen::VectorXd FM = Eigen::VectorXd::Zero(n), tau = Eigen::VectorXd::Zero(m);
        for (int k = 0; k < n; ++k) FM(k) = drive_torques ? 0.0 : f(rng);
        for (int k = 0; k < m; ++k) tau(k) = drive_torques ? f(rng) : 0.0;
        const Eigen::VectorXd ddx = acceleration(x, dx, FM, tau);  // leaves terms at (x, x')
        Eigen::MatrixXd d_x(n, n), d_dx(n, n);
        model->reduced_acceleration_derivatives(terms, ddx, drive_torques ? tau : Eigen::VectorXd(),
                                                d_x, d_dx);
        const double h = 1e-6;
        for (int j = 0; j < n; ++j) {
          Eigen::VectorXd xp = x, xm = x, dxp = dx, dxm = dx;
          xp(j) += h;
          xm(j) -= h;
          dxp(j) += h;
          dxm(j) -= h;
          const Eigen::VectorXd col_x =
              (acceleration(xp, dx, FM, tau) - acceleration(xm, dx, FM, tau)) / (2 * h);
          const Eigen::VectorXd col_dx =
              (acceleration(x, dxp, FM, tau) - acceleration(x, dxm, FM, tau)) / (2 * h);
          const double ex = (col_x - d_x.col(j)).norm() / d_x.col(j).norm();
          const double ev = (col_dx - d_dx.col(j)).norm() / d_dx.col(j).norm();
          EXPECT_LT(ex, 1e-6) << "dx''/dx column " << j << "\n" << d_x << "\n" << col_x;
          EXPECT_LT(ev, 1e-6) << "dx''/dx' column " << j << "\n" << d_dx << "\n" << col_dx;
          worst = std::max({worst, ex, ev});
        }
      }
    }
  }
  std::ostringstream text;
  text << worst;
  RecordProperty("worst_relative_difference", text.str());
}

TEST_P(RobotModelTest, ForwardKinematicsInvertsInverseKinematics) {
  for (const auto& x : poses()) {
    const Eigen::VectorXd s = s_of(x);
    Eigen::VectorXd estimate = x + test_pose(model_, 2e-3, -1e-3, 1e-2);  // the last estimate
    const double residual =
        model_.forward_kinematics(s.segment(model_.dof(), model_.arm_count()), estimate);
    EXPECT_LT(residual, 1e-12);
    EXPECT_LT((estimate - x).norm(), 1e-12);
  }
}

TEST_P(RobotModelTest, HomeIsFarFromBothSingularities) {
  SingularityMeasure m;
  ASSERT_TRUE(model_.singularity_at(model_.description().home.head(model_.dof()), m));
  EXPECT_GT(m.leg, 0.5);
  EXPECT_GT(m.actuation, 0.1);
}

TEST_P(RobotModelTest, MassMatrixIsSymmetricPositiveDefinite) {
  for (const auto& x : poses()) {
    Eigen::MatrixXd M(model_.coordinate_count(), model_.coordinate_count());
    model_.mass_matrix(s_of(x), M);
    EXPECT_TRUE(M.isApprox(M.transpose()));
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(M).info(), Eigen::Success);
  }
}

// The block structure of (1) that the plant's solve relies on (ArmTerms): assembled, the blocks
// are the dense terms, zeros included, at seeded states on and off f(s) = 0 with gravity.
TEST_P(RobotModelTest, BlockTermsAreTheDenseTermsInBlocks) {
  RobotDescription vertical = model_.description();
  vertical.gravity = Eigen::Vector2d(1.5, -9.81);
  const RobotModel model(vertical);
  const int n = model.dof(), m = model.arm_count(), ns = model.coordinate_count();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> off(-1e-3, 1e-3), v(-2.0, 2.0);
  BlockTerms blocks;
  for (const auto& x : poses()) {
    Eigen::VectorXd s = s_of(x), ds(ns);
    for (int j = 0; j < ns; ++j) {
      s(j) += off(rng);
      ds(j) = v(rng);
    }
    model.block_terms(s, ds, blocks);
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(ns, ns), Phi = Eigen::MatrixXd::Zero(2 * m, ns);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(ns), f(2 * m), rate(2 * m);
    M.topLeftCorner(n, n) = blocks.M_x.head(n).asDiagonal();
    g.head(n) = blocks.g_x.head(n);
    for (int i = 0; i < m; ++i) {
      const ArmTerms& a = blocks.arms[static_cast<std::size_t>(i)];
      const int j[2] = {model.q1_index(i), model.q2_index(i)};
      for (int r = 0; r < 2; ++r) {
        g(j[r]) = a.g(r);
        for (int c = 0; c < 2; ++c) {
          M(j[r], j[c]) = a.M(r, c);
          Phi(2 * i + r, j[c]) = a.Phi_q(r, c);
        }
      }
      Phi.block(2 * i, 0, 2, n) = a.Phi_x.leftCols(n);
      EXPECT_TRUE(a.Phi_x.rightCols(kMaxDof - n).isZero(0.0));
      f.segment<2>(2 * i) = a.f;
      rate.segment<2>(2 * i) = a.rate_product;
    }
    Eigen::MatrixXd M_dense(ns, ns), Phi_dense(2 * m, ns);
    Eigen::VectorXd g_dense(ns), f_dense(2 * m), rate_dense(2 * m);
    model.mass_matrix(s, M_dense);
    model.right_side(s, ds, g_dense);
    model.constraints(s, f_dense);
    model.constraint_jacobian(s, Phi_dense);
    model.constraint_rate_product(s, ds, rate_dense);
    constexpr double kRounding = 1e-15;
    EXPECT_LT((M - M_dense).lpNorm<Eigen::Infinity>(), kRounding * M_dense.norm());
    EXPECT_LT((g - g_dense).lpNorm<Eigen::Infinity>(), kRounding * g_dense.norm());
    EXPECT_LT((f - f_dense).lpNorm<Eigen::Infinity>(), 1e-15);  // [m]: a few eps of a 1 m robot
    EXPECT_LT((Phi - Phi_dense).lpNorm<Eigen::Infinity>(), kRounding * Phi_dense.norm());
    EXPECT_LT((rate - rate_dense).lpNorm<Eigen::Infinity>(), kRounding * rate_dense.norm());

    BlockTerms constraints_only = blocks;
    constraints_only.arms[0].f.setConstant(7.0);
    constraints_only.arms[0].Phi_q.setConstant(7.0);
    model.constraint_blocks(s, constraints_only);
    EXPECT_EQ(constraints_only.arms[0].f, blocks.arms[0].f);
    EXPECT_EQ(constraints_only.arms[0].Phi_q, blocks.arms[0].Phi_q);
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, RobotModelTest,
                         ::testing::ValuesIn(test::shipped_robot_names()));

TEST(RobotModel, UnreachablePoseIsReported) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  Eigen::VectorXd q1(4), q2(4);
  EXPECT_FALSE(model.inverse_kinematics(Eigen::Vector3d(0.5, 0.0, 0.0), q1, q2));
}

TEST(RobotModel, SingularityMeasureFallsAsALegStretches) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  SingularityMeasure near_home, far;
  ASSERT_TRUE(model.singularity_at(Eigen::Vector3d(0.0, 0.0, 0.0), near_home));
  ASSERT_TRUE(model.singularity_at(Eigen::Vector3d(0.05, 0.05, 0.0), far));
  EXPECT_LT(far.leg, near_home.leg);
}

TEST(RobotConfig, NegativeLengthNamesFileAndKey) {
  const std::string file = ::testing::TempDir() + "bad_robot.yaml";
  {
    std::ofstream out(file);
    out << "name: bad\nplatform: {kind: rigid, mass: 1, inertia: 0.01}\n"
           "arms:\n  - {base: [0,0], attachment: [0,0], l1: 0.2, l2: 0.2, elbow: 1, torque_limit: "
           "1}\n"
           "  - {base: [1,0], attachment: [0,0], l1: -0.3, l2: 0.2, elbow: 1, torque_limit: 1}\n"
           "  - {base: [0,1], attachment: [0,0], l1: 0.2, l2: 0.2, elbow: 1, torque_limit: 1}\n";
  }
  try {
    load_robot_description(file);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_robot.yaml: arms[1].l1: must be > 0"),
              std::string::npos)
        << e.what();
  }
}

/// The shipped laboratory robot's file with `home` replaced.
std::string robot_with_home(const std::string& name, const std::string& home) {
  std::ifstream in(test::source_path("config/robots/planar_4rrr.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string robot = text.str();
  const std::size_t at = robot.find("home: [0.0, 0.0, 0.0]");
  robot.replace(at, std::string("home: [0.0, 0.0, 0.0]").size(), "home: " + home);
  const std::string file = ::testing::TempDir() + name;
  std::ofstream(file) << robot;
  return file;
}

TEST(RobotConfig, AnUnreachableHomeIsRefusedNamingTheKeyAndTheArm) {
  try {
    load_robot_description(robot_with_home("far_home.yaml", "[0.9, 0.0, 0.0]"));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("far_home.yaml: home: outside the workspace: arm "), std::string::npos)
        << message;
  }
}

TEST(RobotConfig, AHomeInsideTheSingularityMarginIsRefused) {
  // Reachable (arm 0 reaches 0.9998 m of its l1 + l2 = 1 m), but with that leg nearly stretched.
  try {
    load_robot_description(robot_with_home("stretched_home.yaml", "[0.207, 0.207, 0.0]"));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("stretched_home.yaml: home: leg singularity measure "),
              std::string::npos)
        << message;
    EXPECT_NE(message.find(" < margin 0.15 (arm 0)"), std::string::npos) << message;
  }
  EXPECT_NO_THROW(load_robot_description(robot_with_home("fine_home.yaml", "[0.05, 0.02, 0.1]")));
}

TEST(RobotConfig, UnknownKeyIsAnError) {
  const std::string file = ::testing::TempDir() + "typo_robot.yaml";
  {
    std::ofstream out(file);
    out << "name: typo\nplatform: {kind: rigid, mass: 1, inertia: 0.01, masss: 2}\narms: []\n";
  }
  EXPECT_THROW(load_robot_description(file), ConfigError);
}

}  // namespace
}  // namespace pgpc
