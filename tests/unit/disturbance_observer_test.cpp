// The disturbance observer (control/disturbance_observer.hpp) on exact linear models.

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "control/disturbance_observer.hpp"
#include "malloc_counter.hpp"

namespace pgpc {
namespace {

/// X = [x; x'] of a unit-mass double integrator per axis, exact ZOH over Ts.
DiscreteModel double_integrator(int n, double Ts, double mass) {
  DiscreteModel m;
  m.A = StateMatrix::Identity(2 * n, 2 * n);
  m.A.topRightCorner(n, n) = Ts * PoseMatrix::Identity(n, n);
  m.B = StateInputMatrix::Zero(2 * n, n);
  m.B.topRows(n) = 0.5 * Ts * Ts / mass * PoseMatrix::Identity(n, n);
  m.B.bottomRows(n) = Ts / mass * PoseMatrix::Identity(n, n);
  m.d = StateVector::Zero(2 * n);
  return m;
}

/// The true plant: the model plus a force the model lacks.
StateVector step(const DiscreteModel& m, const StateVector& X, const Eigen::VectorXd& u,
                 const Eigen::VectorXd& disturbance) {
  return m.A * X + m.B * (u + disturbance) + m.d;
}

TEST(DisturbanceObserver, AConstantForceIsFoundAfterOneSampleWithGainOne) {
  const int n = 3;
  const DiscreteModel m = double_integrator(n, 0.01, 4.0);
  DisturbanceObserver observer;
  observer.configure(n, ObserverSettings{}, 0.01);
  const Eigen::Vector3d force(0.7, -1.3, 0.05), u(0.2, 0.1, -0.02);
  StateVector X = StateVector::Zero(2 * n);
  for (int k = 0; k < 3; ++k) {
    observer.remember(m, m.B, X, u);
    X = step(m, X, u, force);
    ASSERT_TRUE(observer.update(X));
    EXPECT_LT((observer.disturbance() - force).norm(), 1e-9 * force.norm()) << "sample " << k;
  }
}

TEST(DisturbanceObserver, AKnownStepIsKeptOutOfTheDisturbance) {
  // The plant moves by a force and by a state increment the controller predicts itself (the
  // drive model's friction moment); told the increment, the observer finds the force alone.
  const int n = 3;
  const DiscreteModel m = double_integrator(n, 0.01, 4.0);
  DisturbanceObserver told, blind;
  told.configure(n, ObserverSettings{}, 0.01);
  blind.configure(n, ObserverSettings{}, 0.01);
  const Eigen::Vector3d force(0.7, -1.3, 0.05), u(0.2, 0.1, -0.02);
  StateVector known = StateVector::Zero(2 * n);
  known.head(n) = Eigen::Vector3d(2e-6, -1e-6, 5e-7);  // a pose increment [m, m, rad]
  StateVector X = StateVector::Zero(2 * n);
  for (int k = 0; k < 3; ++k) {
    told.remember(m, m.B, X, u, known);
    blind.remember(m, m.B, X, u);
    X = step(m, X, u, force) + known;
    ASSERT_TRUE(told.update(X));
    ASSERT_TRUE(blind.update(X));
    EXPECT_LT((told.disturbance() - force).norm(), 1e-9 * force.norm()) << "sample " << k;
  }
  // Once d^ holds the force, told, the prediction is exact; not told, the observer reads the
  // increment as an error of its prediction (its pose rows; a pose-only increment moves d^
  // little: the fit leans on the velocity rows).
  EXPECT_LT(told.innovation().norm(), 1e-6 * known.norm());
  EXPECT_GT(blind.innovation().head(n).norm(), 0.5 * known.head(n).norm());
}

TEST(DisturbanceObserver, ASmallerGainConvergesGeometrically) {
  const int n = 2;
  const DiscreteModel m = double_integrator(n, 0.01, 1.0);
  ObserverSettings s;
  s.gain = 0.25;
  DisturbanceObserver observer;
  observer.configure(n, s, 0.01);
  const Eigen::Vector2d force(2.0, -1.0), u = Eigen::Vector2d::Zero();
  StateVector X = StateVector::Zero(2 * n);
  for (int k = 1; k <= 20; ++k) {
    observer.remember(m, m.B, X, u);
    X = step(m, X, u, force);
    observer.update(X);
    // The remaining error shrinks by (1 - gain) each sample.
    EXPECT_NEAR((force - observer.disturbance()).norm(), std::pow(0.75, k) * force.norm(),
                1e-9 * force.norm())
        << "sample " << k;
  }
}

TEST(DisturbanceObserver, SwitchedOffItEstimatesNothing) {
  const DiscreteModel m = double_integrator(3, 0.01, 1.0);
  ObserverSettings s;
  s.enabled = false;
  DisturbanceObserver observer;
  observer.configure(3, s, 0.01);
  observer.remember(m, m.B, StateVector::Zero(6), Eigen::Vector3d::Zero());
  observer.update(StateVector::Constant(6, 1.0));
  EXPECT_TRUE(observer.disturbance().isZero(0.0));
}

TEST(DisturbanceObserver, AVelocityGainTakesThatShareOfTheVelocityInnovation) {
  const int n = 2;
  const DiscreteModel m = double_integrator(n, 0.01, 1.0);
  ObserverSettings s;
  s.velocity_gain = 0.25;
  DisturbanceObserver observer;
  observer.configure(n, s, 0.01);
  const Eigen::Vector2d u(0.3, -0.2);
  const StateVector X0 = StateVector::Zero(2 * n);
  observer.remember(m, m.B, X0, u);
  const StateVector predicted = step(m, X0, u, Eigen::Vector2d::Zero());
  StateVector measured = predicted;
  measured.tail(n) += Eigen::Vector2d(1e-3, -2e-3);  // velocity noise, positions exact
  ASSERT_TRUE(observer.update(measured));
  // x'^ = x'_pred + L (x'_meas - x'_pred); the pose as measured.
  EXPECT_LT((observer.state().head(n) - measured.head(n)).norm(), 1e-15);
  const Eigen::Vector2d expected =
      predicted.tail(n) + 0.25 * (measured.tail(n) - predicted.tail(n));
  EXPECT_LT((observer.state().tail(n) - expected).norm(), 1e-12);
  EXPECT_LT((observer.innovation().tail(n) - 0.25 * (measured.tail(n) - predicted.tail(n))).norm(),
            1e-12);
  // Gain 1 (the default): the state is the measurement.
  DisturbanceObserver plain;
  plain.configure(n, ObserverSettings{}, 0.01);
  plain.remember(m, m.B, X0, u);
  ASSERT_TRUE(plain.update(measured));
  EXPECT_TRUE(plain.state().isApprox(measured, 0.0));
}

/// The steady-state error covariance of the per-DOF filter [v; a] with the gain K (any
/// stabilising one): the fixed point of P = (I - K H) (F P F^T + Q) (I - K H)^T + K R K^T.
Eigen::Matrix2d error_covariance(const Eigen::Vector2d& K, double Ts, double sv, double sa) {
  Eigen::Matrix2d F;
  F << 1.0, Ts, 0.0, 1.0;
  const Eigen::RowVector2d H(1.0, 0.0);
  Eigen::Matrix2d Q = Eigen::Matrix2d::Zero();
  Q(1, 1) = sa * sa;
  const Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity() - K * H;
  Eigen::Matrix2d P = Eigen::Matrix2d::Zero();
  for (int i = 0; i < 100000; ++i) {
    P = IKH * (F * P * F.transpose() + Q) * IKH.transpose() + sv * sv * K * K.transpose();
  }
  return P;
}

TEST(DisturbanceObserver, TheKalmanGainMinimisesTheSteadyStateErrorOfEveryComponent) {
  // The with_drives encoders' velocity channel (1e-3 rad/s) and a disturbance whose
  // acceleration changes by 0.5 rad/s^2 per sample: any other gain leaves a larger error.
  const double Ts = 0.01, sv = 1e-3, sa = 0.5;
  const Eigen::Vector2d K = steady_state_gain(Ts, sv, sa);
  const Eigen::Matrix2d P = error_covariance(K, Ts, sv, sa);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector2d other =
        K.cwiseProduct(Eigen::Vector2d(1.0 + 0.05 * uniform(rng), 1.0 + 0.05 * uniform(rng)));
    const Eigen::Matrix2d Po = error_covariance(other, Ts, sv, sa);
    // P_other - P is positive semi-definite: every diagonal entry at least as large.
    for (int i = 0; i < 2; ++i) EXPECT_GE(Po(i, i), P(i, i) * (1.0 - 1e-9)) << trial << " " << i;
  }
  EXPECT_GT(K(0), 0.0);
  EXPECT_LT(K(0), 1.0);
  EXPECT_LT(std::sqrt(P(0, 0)), sv);  // the filtered velocity is better than its reading
  // Far more process noise than reading noise: the reading itself (gain 1, K_a -> 1 / Ts).
  EXPECT_NEAR(steady_state_gain(Ts, 1e-9, 1e3)(0), 1.0, 1e-6);
}

TEST(DisturbanceObserver, TheKalmanFormFindsAConstantForceUnderNoisyEncoders) {
  const int n = 2;
  const double Ts = 0.01, mass = 0.4, sv = 1e-3;
  const DiscreteModel m = double_integrator(n, Ts, mass);
  ObserverSettings s;
  s.velocity_noise = sv;
  s.disturbance_noise = 0.01;  // K = [0.36; 8.0 1/s]: sqrt(0.36) sv on the velocity
  DisturbanceObserver observer;
  observer.configure(n, s, Ts);
  const Eigen::Vector2d force(0.3, -0.2), u = Eigen::Vector2d::Zero();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  StateVector X = StateVector::Zero(2 * n), estimate = X;
  double velocity_error = 0.0, measured_error = 0.0;
  int counted = 0;
  for (int k = 0; k < 600; ++k) {
    observer.remember(m, m.B, estimate, u);
    X = step(m, X, u, force);
    StateVector measured = X;
    for (int i = 0; i < n; ++i) measured(n + i) += sv * normal(rng);
    ASSERT_TRUE(observer.update(measured));
    observer.extrapolate(Eigen::Vector2d::Zero());
    estimate = observer.state();
    if (k >= 300) {
      velocity_error += (estimate.tail(n) - X.tail(n)).squaredNorm();
      measured_error += (measured.tail(n) - X.tail(n)).squaredNorm();
      ++counted;
    }
  }
  // The force within 10 % (its estimate's noise: a fraction of M sv / Ts = 0.04 N), the
  // velocity less noisy than its reading.
  EXPECT_LT((observer.disturbance() - force).norm(), 0.1 * force.norm());
  EXPECT_LT(std::sqrt(velocity_error / counted), 0.7 * std::sqrt(measured_error / counted));
}

TEST(DisturbanceObserver, AnAccelerationTrendPredictsAnInertiaErrorAndAddsNothingAtRest) {
  // The plant is 30 % heavier than the model: the force the model lacks is -0.3 M a. The
  // planned acceleration a(k) = sin(k Ts 2 pi); u makes the plant follow it exactly.
  const int n = 1;
  const double Ts = 0.01, mass = 2.0, plant_mass = 2.6;
  const DiscreteModel m = double_integrator(n, Ts, mass);
  ObserverSettings plain_settings, trend_settings;
  trend_settings.acceleration_trend = true;
  DisturbanceObserver plain, trend;
  plain.configure(n, plain_settings, Ts);
  trend.configure(n, trend_settings, Ts);
  StateVector X = StateVector::Zero(2);
  double a_prev = 0.0, plain_error = 0.0, trend_error = 0.0;
  Eigen::VectorXd change(1);
  for (int k = 0; k < 300; ++k) {
    const double a = std::sin(2.0 * 3.141592653589793 * k * Ts);
    change(0) = a - a_prev;
    a_prev = a;
    const double lacking = (mass - plant_mass) * a;  // d = M a - M_p a
    const Eigen::VectorXd pp = plain.extrapolate(change), pt = trend.extrapolate(change);
    if (k >= 100) {
      plain_error = std::max(plain_error, std::abs(pp(0) - lacking));
      trend_error = std::max(trend_error, std::abs(pt(0) - lacking));
    }
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, plant_mass * a);
    plain.remember(m, m.B, X, u);
    trend.remember(m, m.B, X, u);
    X = step(m, X, u, Eigen::VectorXd::Constant(1, lacking));
    ASSERT_TRUE(plain.update(X));
    ASSERT_TRUE(trend.update(X));
  }
  EXPECT_NEAR(trend.trend()(0, 0), mass - plant_mass, 1e-6);
  EXPECT_LT(trend_error, 0.01 * plain_error);
  // At rest the planned acceleration does not change: the prediction is d^ itself.
  EXPECT_TRUE(trend.extrapolate(Eigen::VectorXd::Zero(1)).isApprox(trend.disturbance(), 0.0));
}

/// The force trend on a plant `plant_mass` / `mass` times the model's: u(k) = plant_mass a(k),
/// a(k) = sin(k Ts 2 pi); the force the model lacks is D u, D = mass / plant_mass - 1. Returns
/// the largest |d_p - D u| from k = 100 on; `hold` holds every pair.
double run_force_trend(DisturbanceObserver& observer, double mass, double plant_mass, bool hold) {
  const double Ts = 0.01;
  const DiscreteModel m = double_integrator(1, Ts, mass);
  StateVector X = StateVector::Zero(2);
  double error = 0.0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::VectorXd u =
        Eigen::VectorXd::Constant(1, plant_mass * std::sin(2.0 * 3.141592653589793 * k * Ts));
    const Eigen::VectorXd lacking = (mass / plant_mass - 1.0) * u;
    observer.extrapolate(Eigen::VectorXd::Zero(1));
    observer.apply_force(u, hold);
    if (k >= 100) error = std::max(error, std::abs(observer.predicted_force()(0) - lacking(0)));
    observer.remember(m, m.B, X, u);
    X = step(m, X, u, lacking);
    EXPECT_TRUE(observer.update(X));
  }
  return error;
}

TEST(DisturbanceObserver, AForceTrendFindsAMassErrorFromTheAppliedForce) {
  // A plant 30 % heavier than the model: D = 2 / 2.6 - 1 = -0.231, within kMaxForceGain.
  // The pairs are exact here: with a negligible prior (eps) the fit is D itself.
  const double mass = 2.0, plant_mass = 2.6;
  ObserverSettings settings;
  settings.force_trend = true;
  settings.force_trend_regularisation = 1e-9;
  DisturbanceObserver plain, trend, held;
  plain.configure(1, ObserverSettings{}, 0.01);
  trend.configure(1, settings, 0.01);
  held.configure(1, settings, 0.01);
  const double plain_error = run_force_trend(plain, mass, plant_mass, false);
  const double trend_error = run_force_trend(trend, mass, plant_mass, false);
  EXPECT_NEAR(trend.force_gain()(0, 0), mass / plant_mass - 1.0, 1e-6);
  EXPECT_LT(trend_error, 0.01 * plain_error);
  // Held at every sample the fit learns nothing: d_p is the deadbeat d^ (the plain error).
  const double held_error = run_force_trend(held, mass, plant_mass, true);
  EXPECT_EQ(held.force_gain()(0, 0), 0.0);
  EXPECT_NEAR(held_error, plain_error, 1e-9 * plain_error);
}

TEST(DisturbanceObserver, TheForceTrendIsBoundedAtAMassErrorItMayBelieve) {
  // Twice the model's mass (D = -0.5): the fit stops at -kMaxForceGain.
  ObserverSettings settings;
  settings.force_trend = true;
  DisturbanceObserver trend;
  trend.configure(1, settings, 0.01);
  run_force_trend(trend, 2.0, 4.0, false);
  EXPECT_EQ(trend.force_gain()(0, 0), -kMaxForceGain);
  // One trend or the other, and not with the Kalman form.
  settings.acceleration_trend = true;
  EXPECT_THROW(trend.configure(1, settings, 0.01), std::invalid_argument);
  settings.acceleration_trend = false;
  settings.velocity_noise = 1e-3;
  settings.disturbance_noise = 0.05;
  EXPECT_THROW(trend.configure(1, settings, 0.01), std::invalid_argument);
}

TEST(DisturbanceObserver, UpdateAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  const DiscreteModel m = double_integrator(3, 0.01, 1.0);
  DisturbanceObserver observer;
  ObserverSettings s;
  s.velocity_gain = 0.5;
  observer.configure(3, s, 0.01);
  const StateVector X = StateVector::Constant(6, 0.001);
  const Eigen::Vector3d u(0.1, 0.2, 0.3);
  ObserverSettings ks;
  ks.velocity_noise = 1e-3;
  ks.disturbance_noise = 1.0;
  DisturbanceObserver kalman;
  kalman.configure(3, ks, 0.01);
  ObserverSettings ts;
  ts.acceleration_trend = true;
  DisturbanceObserver trend;
  trend.configure(3, ts, 0.01);
  const Eigen::Vector3d change(0.01, -0.02, 0.03);
  const StateVector noisy = X + StateVector::Constant(6, 1e-6);
  ObserverSettings fs;
  fs.force_trend = true;
  DisturbanceObserver force;
  force.configure(3, fs, 0.01);
  test::MallocCounter counter;
  for (int k = 0; k < 5; ++k) {
    observer.remember(m, m.B, X, u);
    observer.update(X);
    kalman.remember(m, m.B, X, u);
    kalman.update(k % 2 == 0 ? X : noisy);
    kalman.extrapolate(change);
    trend.remember(m, m.B, X, u);
    trend.update(k % 2 == 0 ? X : noisy);
    trend.extrapolate(change);
    force.extrapolate(change);
    force.apply_force(k % 2 == 0 ? u : 2.0 * u, k == 3);
    force.remember(m, m.B, X, u);
    force.update(k % 2 == 0 ? X : noisy);
  }
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace pgpc
