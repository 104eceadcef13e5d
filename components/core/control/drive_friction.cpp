#include "control/drive_friction.hpp"

#include <cmath>

namespace pgpc {

namespace {

/// ln cosh(x), without overflow: |x| + ln(1 + e^(-2|x|)) - ln 2.
double log_cosh(double x) noexcept {
  const double a = std::abs(x);
  return a + std::log1p(std::exp(-2.0 * a)) - std::log(2.0);
}

/// The mean of c tanh(v / v_eps) over a ramp from v0 to v1: c v_eps (ln cosh(v1 / v_eps) -
/// ln cosh(v0 / v_eps)) / (v1 - v0); c tanh of the mean where v1 and v0 agree to 1e-6 v_eps.
double coulomb_mean(double c, double v_eps, double v0, double v1) noexcept {
  if (std::abs(v1 - v0) > 1e-6 * v_eps) {
    return c * v_eps * (log_cosh(v1 / v_eps) - log_cosh(v0 / v_eps)) / (v1 - v0);
  }
  return c * std::tanh(0.5 * (v0 + v1) / v_eps);
}

}  // namespace

double DriveFriction::torque(double v) const noexcept {
  const double friction = viscous * v;
  return coulomb > 0.0 ? friction + coulomb * std::tanh(v / coulomb_velocity) : friction;
}

double DriveFriction::slope(double v) const noexcept {
  if (!(coulomb > 0.0)) return viscous;
  const double t = std::tanh(v / coulomb_velocity);
  return viscous + coulomb / coulomb_velocity * (1.0 - t * t);
}

void DriveFriction::over_ramp(double v0, double v1, double& mean, double& moment) const noexcept {
  mean = 0.5 * viscous * (v0 + v1);
  moment = -viscous * (v1 - v0) / 12.0;
  if (!(coulomb > 0.0)) return;
  mean += coulomb_mean(coulomb, coulomb_velocity, v0, v1);
  // sum_i h (1/2 - s_i) mean_i, s_i the middle of part i, h = 1 / kParts
  constexpr int kParts = 8;
  constexpr double h = 1.0 / kParts;
  double from = v0;
  for (int i = 0; i < kParts; ++i) {
    const double to = v0 + (v1 - v0) * (i + 1) * h;
    moment += h * (0.5 - (i + 0.5) * h) * coulomb_mean(coulomb, coulomb_velocity, from, to);
    from = to;
  }
}

}  // namespace pgpc
