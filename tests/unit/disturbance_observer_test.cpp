// The disturbance observer (control/disturbance_observer.hpp) on exact linear models.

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
  observer.configure(n, ObserverSettings{});
  const Eigen::Vector3d force(0.7, -1.3, 0.05), u(0.2, 0.1, -0.02);
  StateVector X = StateVector::Zero(2 * n);
  for (int k = 0; k < 3; ++k) {
    observer.remember(m, m.B, X, u);
    X = step(m, X, u, force);
    ASSERT_TRUE(observer.update(X));
    EXPECT_LT((observer.disturbance() - force).norm(), 1e-9 * force.norm()) << "sample " << k;
  }
}

TEST(DisturbanceObserver, ASmallerGainConvergesGeometrically) {
  const int n = 2;
  const DiscreteModel m = double_integrator(n, 0.01, 1.0);
  ObserverSettings s;
  s.gain = 0.25;
  DisturbanceObserver observer;
  observer.configure(n, s);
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
  observer.configure(3, s);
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
  observer.configure(n, s);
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
  plain.configure(n, ObserverSettings{});
  plain.remember(m, m.B, X0, u);
  ASSERT_TRUE(plain.update(measured));
  EXPECT_TRUE(plain.state().isApprox(measured, 0.0));
}

TEST(DisturbanceObserver, UpdateAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  const DiscreteModel m = double_integrator(3, 0.01, 1.0);
  DisturbanceObserver observer;
  ObserverSettings s;
  s.velocity_gain = 0.5;
  observer.configure(3, s);
  const StateVector X = StateVector::Constant(6, 0.001);
  const Eigen::Vector3d u(0.1, 0.2, 0.3);
  test::MallocCounter counter;
  for (int k = 0; k < 5; ++k) {
    observer.remember(m, m.B, X, u);
    observer.update(X);
  }
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace pgpc
