// Linearisation (6), prediction (7)-(8), the two laws (11) and (13)-(16), and the controller step.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <Eigen/SVD>

#include "central_difference.hpp"
#include "control/controller_config.hpp"
#include "control/path_controller.hpp"
#include "malloc_counter.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

using test::load_shipped_robot;
using test::test_pose;

constexpr double kTs = 0.01;

Eigen::VectorXd operating_state(const RobotModel& model) {
  Eigen::VectorXd X(2 * model.dof());
  X.head(model.dof()) = test_pose(model, 0.012, -0.008, 0.05);
  X.tail(model.dof()) = test_pose(model, 0.04, 0.03, -0.2);
  return X;
}

Eigen::VectorXd operating_input(const RobotModel& model, Design design) {
  const int nu = design == Design::kTwoStep ? model.dof() : model.arm_count();
  Eigen::VectorXd u(nu);
  for (int i = 0; i < nu; ++i) u(i) = 0.3 * std::sin(1.0 + i);
  return u;
}

struct DesignCase {
  std::string robot;
  Design design;
};

class LinearizationTest : public ::testing::TestWithParam<DesignCase> {};

TEST_P(LinearizationTest, ContinuousJacobiansMatchFivePointDifferences) {
  const RobotModel model = load_shipped_robot(GetParam().robot);
  Linearizer lin;
  lin.configure(model, GetParam().design, kTs);
  const Eigen::VectorXd X0 = operating_state(model), u0 = operating_input(model, GetParam().design);
  DiscreteModel dm;
  ASSERT_EQ(lin.linearize(X0, u0, dm), LinearizeStatus::kOk);

  // Independent route: a five-point stencil (error h^4) on the nonlinear dynamics.
  const double h = 1e-4;
  const int nx = static_cast<int>(X0.size());
  Eigen::VectorXd F[4];
  for (auto& f : F) f.resize(nx);
  for (int j = 0; j < nx; ++j) {
    const double offsets[4] = {-2 * h, -h, h, 2 * h};
    for (int q = 0; q < 4; ++q) {
      Eigen::VectorXd X = X0;
      X(j) += offsets[q];
      ASSERT_TRUE(lin.dynamics(X, u0, F[q]));
    }
    const Eigen::VectorXd col = (F[0] - 8 * F[1] + 8 * F[2] - F[3]) / (12 * h);
    EXPECT_LT((col - dm.Ac.col(j)).norm(), 1e-6 * (1.0 + col.norm())) << "column " << j;
  }
  for (int j = 0; j < static_cast<int>(u0.size()); ++j) {
    Eigen::VectorXd up = u0, um = u0, Fp(nx), Fm(nx);
    up(j) += 1e-3;
    um(j) -= 1e-3;
    ASSERT_TRUE(lin.dynamics(X0, up, Fp));
    ASSERT_TRUE(lin.dynamics(X0, um, Fm));
    EXPECT_LT(((Fp - Fm) / 2e-3 - dm.Bc.col(j)).norm(), 1e-9 * (1.0 + dm.Bc.col(j).norm()));
  }
  // The affine term makes the linear model exact at the operating point.
  Eigen::VectorXd F0(nx);
  ASSERT_TRUE(lin.dynamics(X0, u0, F0));
  EXPECT_LT((dm.Ac * X0 + dm.Bc * u0 + dm.c - F0).norm(), 1e-12 * (1.0 + F0.norm()));
}

// Issue 14: the exact dF/dX against the central differences it replaced, at seeded reachable
// states with non-zero velocities and inputs; in the direct design dF/dX holds d(R^T T)/dx u0.
TEST_P(LinearizationTest, ExactJacobianMatchesCentralDifferences) {
  const RobotModel model = load_shipped_robot(GetParam().robot);
  Linearizer lin;
  lin.configure(model, GetParam().design, kTs);
  const int n = model.dof(), nx = 2 * n, nu = lin.input_size();
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> p(-0.03, 0.03), r(-0.2, 0.2), v(-0.3, 0.3), w(-2.0, 2.0),
      f(-0.5, 0.5);
  double worst = 0.0;
  for (int sample = 0; sample < 10; ++sample) {
    Eigen::VectorXd X0(nx), u0(nu);
    X0.head(n) = test_pose(model, p(rng), p(rng), r(rng));
    X0.tail(n) = test_pose(model, v(rng), v(rng), w(rng));
    for (int i = 0; i < nu; ++i) u0(i) = f(rng);
    DiscreteModel dm;
    ASSERT_EQ(lin.linearize(X0, u0, dm), LinearizeStatus::kOk) << "sample " << sample;
    Eigen::MatrixXd Ac_fd(nx, nx);
    ASSERT_TRUE(test::central_difference_state_jacobian(lin, X0, u0, Ac_fd));
    // The kinematic rows [0 I] are exact; their differences only round (eps |X0| / h).
    EXPECT_TRUE(dm.Ac.topLeftCorner(n, n).isZero(0.0));
    EXPECT_TRUE(dm.Ac.topRightCorner(n, n).isIdentity(0.0));
    EXPECT_LT((Ac_fd.topRows(n) - dm.Ac.topRows(n)).norm(), 1e-9);
    for (int j = 0; j < nx; ++j) {
      const double rel = (Ac_fd.col(j) - dm.Ac.col(j)).tail(n).norm() / dm.Ac.col(j).tail(n).norm();
      EXPECT_LT(rel, 1e-6) << "sample " << sample << ", column " << j;
      worst = std::max(worst, rel);
    }
  }
  std::ostringstream text;
  text << worst;
  RecordProperty("worst_relative_difference", text.str());
}

TEST_P(LinearizationTest, ZeroOrderHoldMatchesIntegratingTheLinearModel) {
  const RobotModel model = load_shipped_robot(GetParam().robot);
  Linearizer lin;
  lin.configure(model, GetParam().design, kTs);
  const Eigen::VectorXd X0 = operating_state(model), u0 = operating_input(model, GetParam().design);
  DiscreteModel dm;
  ASSERT_EQ(lin.linearize(X0, u0, dm), LinearizeStatus::kOk);
  // RK4 with 1000 steps of X' = Ac X + Bc u + c, u held: independent of the matrix exponential.
  const Eigen::VectorXd u = u0 + Eigen::VectorXd::Constant(u0.size(), 0.1);
  Eigen::VectorXd X = X0;
  const int steps = 1000;
  const double dt = kTs / steps;
  const auto f = [&](const Eigen::VectorXd& Y) -> Eigen::VectorXd {
    return dm.Ac * Y + dm.Bc * u + dm.c;
  };
  for (int i = 0; i < steps; ++i) {
    const Eigen::VectorXd k1 = f(X), k2 = f(X + 0.5 * dt * k1), k3 = f(X + 0.5 * dt * k2),
                          k4 = f(X + dt * k3);
    X += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const Eigen::VectorXd Xd = dm.A * X0 + dm.B * u + dm.d;
  EXPECT_LT((X - Xd).norm(), 1e-13 * (1.0 + X.norm()));
}

TEST_P(LinearizationTest, OneStepPredictionErrorIsOfThirdOrderInTs) {
  // The linear model is exact to first order about the operating point, so its one-step error
  // against the nonlinear model (RK4, fine steps) falls as Ts^3 (position) when Ts halves.
  const RobotModel model = load_shipped_robot(GetParam().robot);
  const Eigen::VectorXd X0 = operating_state(model), u0 = operating_input(model, GetParam().design);
  const int n = model.dof();
  double errors[2] = {0, 0};
  for (int r = 0; r < 2; ++r) {
    const double Ts = kTs / (1 << r);
    Linearizer lin;
    lin.configure(model, GetParam().design, Ts);
    DiscreteModel dm;
    ASSERT_EQ(lin.linearize(X0, u0, dm), LinearizeStatus::kOk);
    Eigen::VectorXd X = X0, k1(X0.size()), k2(X0.size()), k3(X0.size()), k4(X0.size());
    const int steps = 200;
    const double dt = Ts / steps;
    for (int i = 0; i < steps; ++i) {
      ASSERT_TRUE(lin.dynamics(X, u0, k1));
      ASSERT_TRUE(lin.dynamics(X + 0.5 * dt * k1, u0, k2));
      ASSERT_TRUE(lin.dynamics(X + 0.5 * dt * k2, u0, k3));
      ASSERT_TRUE(lin.dynamics(X + dt * k3, u0, k4));
      X += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    errors[r] = (X - (dm.A * X0 + dm.B * u0 + dm.d)).head(n).norm();
  }
  EXPECT_LT(errors[0], 1e-6);  // [m], at Ts = 0.01 s and accelerations of m/s^2
  EXPECT_GT(errors[0] / errors[1], 6.0) << errors[0] << " " << errors[1];
}

INSTANTIATE_TEST_SUITE_P(RobotsAndDesigns, LinearizationTest,
                         ::testing::Values(DesignCase{"planar_4rrr", Design::kTwoStep},
                                           DesignCase{"planar_4rrr", Design::kDirect},
                                           DesignCase{"planar_3rrr", Design::kTwoStep},
                                           DesignCase{"planar_3rrr", Design::kDirect},
                                           DesignCase{"planar_point_3rr", Design::kTwoStep},
                                           DesignCase{"planar_point_3rr", Design::kDirect}),
                         [](const auto& param_info) {
                           return param_info.param.robot +
                                  (param_info.param.design == Design::kTwoStep ? "_two_step"
                                                                               : "_direct");
                         });

TEST(MatrixExponential, MatchesTheRotationGenerator) {
  AugmentedMatrix E = AugmentedMatrix::Zero(2, 2), out(2, 2);
  const double a = 7.5;  // large enough to exercise scaling and squaring
  E(0, 1) = -a;
  E(1, 0) = a;
  matrix_exponential(E, out);
  EXPECT_NEAR(out(0, 0), std::cos(a), 1e-14);
  EXPECT_NEAR(out(1, 0), std::sin(a), 1e-14);
}

// --- The two laws on one problem -------------------------------------------------------------

struct LawProblem {
  Prediction p;
  Eigen::VectorXd w;
  Eigen::VectorXd wv;  ///< planned velocities (the tracking criterion's)
  Eigen::VectorXd u_prev;
  int n = 0;
  int nu = 0;
};

LawProblem make_problem(const RobotModel& model, Design design, int N) {
  Linearizer lin;
  lin.configure(model, design, kTs);
  const Eigen::VectorXd X0 = operating_state(model), u0 = operating_input(model, design);
  DiscreteModel dm;
  EXPECT_EQ(lin.linearize(X0, u0, dm), LinearizeStatus::kOk);
  LawProblem lp;
  lp.n = model.dof();
  lp.nu = lin.input_size();
  resize_prediction(lp.p, N, lp.n, lp.nu, true);
  predict(dm, X0, N, lp.n, lp.p);
  // Reference: the free response plus a smooth offset of a few millimetres (moving at 0.1 m/s).
  lp.w = lp.p.f;
  lp.wv = lp.p.fv;
  for (int j = 0; j < N; ++j) lp.w.segment(j * lp.n, lp.n).array() += 1e-3 * (j + 1);
  lp.wv.array() += 1e-3 / kTs;
  lp.u_prev = u0;
  return lp;
}

double condition_number(const Eigen::MatrixXd& A) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
  const auto& s = svd.singularValues();
  return s(0) / s(s.size() - 1);
}

struct EquivalenceCase {
  Design design;
  int N;
  double lambda;
  double smoothing;
  double velocity_weight = 0.0;  ///< q_v of the tracking criterion (0: the paper's (9))
};

class LawEquivalenceTest : public ::testing::TestWithParam<EquivalenceCase> {};

// The three forms of one criterion on one problem: the structured square-root recursion (the
// default law), the dense QR of (14)-(16) and the normal equations (11).
TEST_P(LawEquivalenceTest, SquareRootLawsMatchClassicalLaw) {
  const auto c = GetParam();
  const RobotModel model = load_shipped_robot("planar_4rrr");
  LawProblem lp = make_problem(model, c.design, c.N);
  LawSettings s;
  s.horizon = c.N;
  s.lambda = c.lambda;
  s.smoothing = c.smoothing;
  s.velocity_weight = c.velocity_weight;
  PredictiveLaw law;
  law.configure(s, lp.n, lp.nu);
  Eigen::VectorXd u_c(c.N * lp.nu), u_d(c.N * lp.nu), u_s(c.N * lp.nu);
  double j_c = 0, j_d = 0, j_s = 0;
  ASSERT_EQ(law.solve_classical(lp.p, lp.w, lp.wv, lp.u_prev, u_c, j_c), LawStatus::kOk);
  ASSERT_EQ(law.solve_square_root_dense(lp.p, lp.w, lp.wv, lp.u_prev, u_d, j_d), LawStatus::kOk);
  ASSERT_EQ(law.solve_square_root_structured(lp.p, lp.w, lp.wv, lp.u_prev, u_s, j_s),
            LawStatus::kOk);

  // Tolerance from the conditioning: the normal equations of (11) solve a system of condition
  // cond(H) = cond(A)^2, where A is the stacked matrix of (14) (columns scaled as the solve sees
  // them).
  Eigen::MatrixXd H = lp.p.G.transpose() * lp.p.G;
  H.diagonal().array() += c.lambda;
  H += c.velocity_weight * lp.p.Gv.transpose() * lp.p.Gv;
  if (c.smoothing > 0) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Identity(c.N * lp.nu, c.N * lp.nu);
    for (int i = lp.nu; i < c.N * lp.nu; ++i) D(i, i - lp.nu) = -1.0;
    H += c.smoothing * D.transpose() * D;
  }
  const double cond = condition_number(H);
  const double eps = std::numeric_limits<double>::epsilon();
  const double rel_c = (u_c - u_d).norm() / u_d.norm();
  const double rel_s = (u_s - u_d).norm() / u_d.norm();
  EXPECT_LT(rel_c, 10.0 * cond * eps) << "classical, cond(H) = " << cond;
  // The two square-root forms are orthogonal reductions of the same least-squares problem (the
  // condensed one and the one that keeps the states): they agree to the conditioning of A,
  // cond(A) = sqrt(cond(H)), not of H.
  EXPECT_LT(rel_s, 100.0 * std::sqrt(cond) * eps) << "structured, cond(H) = " << cond;
  // |c_z| of (16) is sqrt(J) evaluated directly, in both square-root forms; both are the minimum.
  const double direct_s = law.criterion_root(lp.p, lp.w, lp.wv, lp.u_prev, u_s);
  EXPECT_NEAR(j_d, law.criterion_root(lp.p, lp.w, lp.wv, lp.u_prev, u_d), 1e-9 * (1.0 + j_d));
  EXPECT_NEAR(j_s, direct_s, 1e-9 * j_s) << "structured |c_z| against sqrt(J(u))";
  EXPECT_NEAR(j_s, j_d, 1e-9 * j_d) << "structured against dense |c_z|";
  EXPECT_NEAR(j_c, j_d, 1e-6 * (1.0 + j_d) + 10.0 * cond * eps * j_d);
  RecordProperty("cond_H", std::to_string(cond));
  RecordProperty("relative_difference_classical", std::to_string(rel_c));
  RecordProperty("relative_difference_structured", std::to_string(rel_s));
  std::printf(
      "N %d nu %d lambda %g mu %g qv %g: cond %.3g classical %.3g structured %.3g "
      "|cz| %.6g rel %.3g\n",
      c.N, lp.nu, c.lambda, c.smoothing, c.velocity_weight, cond, rel_c, rel_s, j_s,
      std::abs(j_s - direct_s) / j_s);
}

INSTANTIATE_TEST_SUITE_P(
    HorizonsPenaltiesDesigns, LawEquivalenceTest,
    ::testing::Values(EquivalenceCase{Design::kTwoStep, 1, 1e-12, 0.0},
                      EquivalenceCase{Design::kTwoStep, 5, 1e-12, 0.0},
                      EquivalenceCase{Design::kTwoStep, 10, 1e-12, 0.0},
                      EquivalenceCase{Design::kTwoStep, 10, 1e-10, 0.0},
                      EquivalenceCase{Design::kTwoStep, 10, 5e-8, 0.0},
                      EquivalenceCase{Design::kTwoStep, 10, 5e-8, 1e-6},
                      EquivalenceCase{Design::kTwoStep, 20, 1e-8, 0.0},
                      EquivalenceCase{Design::kTwoStep, 20, 1e-12, 0.0},
                      EquivalenceCase{Design::kTwoStep, 40, 1e-12, 0.0},
                      EquivalenceCase{Design::kTwoStep, 40, 5e-8, 1e-6},
                      EquivalenceCase{Design::kDirect, 1, 1e-10, 0.0},
                      EquivalenceCase{Design::kDirect, 5, 1e-10, 0.0},
                      EquivalenceCase{Design::kDirect, 10, 1e-10, 0.0},
                      EquivalenceCase{Design::kDirect, 10, 5e-8, 1e-6},
                      EquivalenceCase{Design::kDirect, 10, 1e-6, 0.0},
                      EquivalenceCase{Design::kDirect, 20, 1e-10, 0.0},
                      EquivalenceCase{Design::kDirect, 40, 1e-10, 1e-9},
                      // Smoothing alone regularises the redundant direct design.
                      EquivalenceCase{Design::kDirect, 10, 0.0, 1e-8},
                      // The tracking criterion: q_v = (0.2 Ts)^2, its default, and larger.
                      EquivalenceCase{Design::kTwoStep, 1, 1e-12, 0.0, 4e-6},
                      EquivalenceCase{Design::kTwoStep, 5, 1e-12, 0.0, 4e-6},
                      EquivalenceCase{Design::kTwoStep, 10, 1e-12, 0.0, 4e-6},
                      EquivalenceCase{Design::kTwoStep, 10, 1e-12, 1e-9, 4e-6},
                      EquivalenceCase{Design::kTwoStep, 20, 1e-10, 0.0, 1e-4},
                      EquivalenceCase{Design::kTwoStep, 40, 1e-12, 0.0, 4e-6},
                      EquivalenceCase{Design::kTwoStep, 40, 1e-12, 1e-9, 4e-6},
                      EquivalenceCase{Design::kDirect, 1, 1e-12, 0.0, 4e-6},
                      EquivalenceCase{Design::kDirect, 5, 1e-12, 0.0, 4e-6},
                      EquivalenceCase{Design::kDirect, 10, 1e-12, 0.0, 4e-6},
                      EquivalenceCase{Design::kDirect, 10, 5e-8, 1e-6, 4e-6},
                      EquivalenceCase{Design::kDirect, 20, 1e-12, 1e-9, 4e-6},
                      EquivalenceCase{Design::kDirect, 40, 1e-12, 0.0, 4e-6}));

TEST(PredictiveLaw, LambdaToZeroConvergesToTheExactInverseInTheTwoStepDesign) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const int N = 10;
  LawProblem lp = make_problem(model, Design::kTwoStep, N);
  // Two-step: G is square and regular, so lambda -> 0 gives u = G^{-1} (w - f), and the
  // Tikhonov bias is bounded by |u_lambda - u| <= lambda / sigma_min(G)^2 |u|.
  const Eigen::VectorXd exact = lp.p.G.partialPivLu().solve(lp.w - lp.p.f);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(lp.p.G);
  const double smin2 = std::pow(svd.singularValues().minCoeff(), 2);
  for (double ratio : {1e-1, 1e-2, 1e-3, 1e-4}) {
    LawSettings s;
    s.horizon = N;
    s.lambda = ratio * smin2;
    PredictiveLaw law;
    law.configure(s, lp.n, lp.nu);
    Eigen::VectorXd u(N * lp.nu);
    double j = 0;
    ASSERT_EQ(law.solve_square_root_structured(lp.p, lp.w, lp.wv, lp.u_prev, u, j), LawStatus::kOk);
    EXPECT_LE((u - exact).norm(), ratio * exact.norm() * (1.0 + 1e-6)) << "lambda " << s.lambda;
    ASSERT_EQ(law.solve_square_root_dense(lp.p, lp.w, lp.wv, lp.u_prev, u, j), LawStatus::kOk);
    EXPECT_LE((u - exact).norm(), ratio * exact.norm() * (1.0 + 1e-6)) << "lambda " << s.lambda;
  }
  RecordProperty("sigma_min_G", std::to_string(std::sqrt(smin2)));
}

TEST(PredictiveLaw, ZeroLambdaInTheRedundantDirectDesignGivesTheMinimumNormSolution) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  const int N = 5;
  LawProblem lp = make_problem(model, Design::kDirect, N);
  LawSettings s;
  s.horizon = N;
  s.lambda = 0.0;
  PredictiveLaw law;
  law.configure(s, lp.n, lp.nu);
  Eigen::VectorXd u_c(N * lp.nu), u_s(N * lp.nu), u_d(N * lp.nu);
  double j_c = 0, j_s = 0, j_d = 0;
  EXPECT_EQ(law.solve_classical(lp.p, lp.w, lp.wv, lp.u_prev, u_c, j_c), LawStatus::kPseudoInverse);
  EXPECT_EQ(law.solve_square_root_dense(lp.p, lp.w, lp.wv, lp.u_prev, u_d, j_d),
            LawStatus::kPseudoInverse);
  // The structured recursion detects the singular R_uu and falls back to the dense COD.
  EXPECT_EQ(law.solve_square_root_structured(lp.p, lp.w, lp.wv, lp.u_prev, u_s, j_s),
            LawStatus::kPseudoInverse);
  const Eigen::VectorXd expected = lp.p.G.completeOrthogonalDecomposition().solve(lp.w - lp.p.f);
  EXPECT_LT((u_c - expected).norm(), 1e-6 * expected.norm());
  EXPECT_LT((u_d - expected).norm(), 1e-6 * expected.norm());
  EXPECT_EQ(u_s, u_d);
  EXPECT_LT(j_c, 1e-9);  // the redundant inputs track exactly
}

// --- The controller step -----------------------------------------------------------------------

TEST(PathController, StepAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  const RobotModel model = load_shipped_robot("planar_4rrr");
  // Every solver, both designs; the paper criterion with smoothing (the structured law carries
  // u_{j-1} in its state) and the tracking criterion with the observer (velocity rows), with its
  // acceleration trend, its force trend (alone and with a drive model: its friction hold) and in
  // its Kalman form.
  for (const Design design : {Design::kTwoStep, Design::kDirect}) {
    for (const Solver solver :
         {Solver::kClassical, Solver::kSquareRoot, Solver::kSquareRootDense}) {
      // paper; tracking with the acceleration trend; Kalman form; the force trend with a drive
      // model; the force trend
      for (const int variant : {0, 1, 2, 3, 4}) {
        const Criterion criterion = variant == 0 ? Criterion::kPaper : Criterion::kTracking;
        ControllerSettings cs;
        cs.design = design;
        cs.law.solver = solver;
        cs.criterion = criterion;
        cs.law.smoothing = criterion == Criterion::kPaper ? 1e-6 : 0.0;
        cs.observer.enabled = criterion == Criterion::kTracking;
        cs.observer.acceleration_trend = variant == 1;
        cs.observer.force_trend = variant == 3 || variant == 4;
        if (variant == 3) {
          cs.gear_stiffness = 3e5;
          cs.viscous_friction = 0.02;
          cs.coulomb_friction = 0.3;
          cs.coulomb_velocity = 1e-2;
        }
        if (variant == 2) {
          cs.observer.velocity_noise = 1e-3;
          cs.observer.disturbance_noise = 0.05;
        }
        SCOPED_TRACE(std::string(to_string(design)) + " " + to_string(solver) + " " +
                     to_string(criterion) + " observer variant " + std::to_string(variant));
        PathController controller;
        controller.configure(model, cs, kTs);
        controller.reset(test_pose(model, 0.0, 0.0, 0.0));
        Eigen::VectorXd s(model.coordinate_count());
        ASSERT_TRUE(model.physical_coordinates(test_pose(model, 1e-4, 0.0, 0.0), s));
        const Eigen::VectorXd q1 = s.segment(3, 4), dq1 = Eigen::VectorXd::Zero(4);
        Eigen::VectorXd w = Eigen::VectorXd::Zero(cs.law.horizon * 3);
        ControllerOutput out;
        ASSERT_TRUE(usable(controller.step(q1, dq1, w, w, out)))
            << to_string(out.status);  // warm-up
        test::MallocCounter counter;
        for (int i = 0; i < 5; ++i) controller.step(q1, dq1, w, w, out);
        EXPECT_EQ(counter.count(), 0u) << to_string(out.status);
        EXPECT_TRUE(usable(out.status));
      }
    }
  }
}

TEST(PathController, TheDriveModelReadsTheJointSideOfTheGears) {
  // A round trip: the geared controller reads encoders that carry the twist tau / k of its own
  // torque (tau the minimum-norm allocation of its FM, computed here by the pseudo-inverse), the
  // rigid one the joint angles; both must estimate the same pose.
  const RobotModel model = load_shipped_robot("planar_4rrr");
  ControllerSettings cs;
  cs.criterion = Criterion::kTracking;
  cs.observer.enabled = true;
  ControllerSettings geared = cs;
  geared.gear_stiffness = 3e5;
  PathController rigid_controller, geared_controller;
  rigid_controller.configure(model, cs, kTs);
  geared_controller.configure(model, geared, kTs);
  const Eigen::VectorXd x0 = test_pose(model, 0.0, 0.0, 0.0);
  rigid_controller.reset(x0);
  geared_controller.reset(x0);
  Eigen::VectorXd s(model.coordinate_count());
  ASSERT_TRUE(model.physical_coordinates(test_pose(model, 1e-4, -5e-5, 0.0), s));
  const Eigen::VectorXd q1 = s.segment(3, 4), dq1 = Eigen::VectorXd::Zero(4);
  const Eigen::VectorXd w = x0.replicate(cs.law.horizon, 1);
  const Eigen::VectorXd wv = Eigen::VectorXd::Zero(w.size());
  ControllerOutput rigid, geared_out;
  ASSERT_TRUE(usable(rigid_controller.step(q1, dq1, w, wv, rigid)));
  ASSERT_TRUE(usable(geared_controller.step(q1, dq1, w, wv, geared_out)));
  ASSERT_EQ(rigid.u, geared_out.u);  // no torque before the first step: no twist
  const Eigen::MatrixXd RtT = geared_controller.actuation();
  const Eigen::VectorXd tau =
      RtT.transpose() * (RtT * RtT.transpose()).ldlt().solve(Eigen::VectorXd(geared_out.u));
  ASSERT_GT(tau.cwiseAbs().maxCoeff(), 1e-3);  // a twist worth reading: > 3e-9 rad
  ASSERT_TRUE(usable(rigid_controller.step(q1, dq1, w, wv, rigid)));
  ASSERT_TRUE(usable(geared_controller.step(q1 + tau / 3e5, dq1, w, wv, geared_out)));
  EXPECT_LT((geared_out.pose - rigid.pose).cwiseAbs().maxCoeff(), 1e-12);
  // Without the drive model the same encoders read a pose off by the twist.
  PathController blind;
  blind.configure(model, cs, kTs);
  blind.reset(x0);
  ControllerOutput blind_out;
  ASSERT_TRUE(usable(blind.step(q1, dq1, w, wv, blind_out)));
  ASSERT_TRUE(usable(blind.step(q1 + tau / 3e5, dq1, w, wv, blind_out)));
  EXPECT_GT((blind_out.pose - rigid.pose).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(PathController, NonFiniteMeasurementIsRejected) {
  const RobotModel model = load_shipped_robot("planar_4rrr");
  PathController controller;
  controller.configure(model, ControllerSettings{}, kTs);
  controller.reset(Eigen::Vector3d::Zero());
  Eigen::VectorXd q1 = Eigen::VectorXd::Zero(4), dq1 = Eigen::VectorXd::Zero(4);
  q1(2) = std::numeric_limits<double>::quiet_NaN();
  ControllerOutput out;
  EXPECT_EQ(controller.step(q1, dq1, Eigen::VectorXd::Zero(30), Eigen::VectorXd::Zero(30), out),
            ControllerStatus::kBadInput);
  EXPECT_EQ(controller.step(Eigen::VectorXd::Zero(3), dq1, Eigen::VectorXd::Zero(30),
                            Eigen::VectorXd::Zero(30), out),
            ControllerStatus::kBadInput);
}

}  // namespace
}  // namespace pgpc
