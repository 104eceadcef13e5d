// The drive model's friction (control/drive_friction.hpp): its slope against central
// differences, and its mean and first moment over a ramp against a fine quadrature.

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "control/drive_friction.hpp"

namespace pgpc {
namespace {

/// The with_drives plant's datasheet values (config/plants/with_drives.yaml).
constexpr DriveFriction kFriction{0.02, 0.3, 1.0e-2};

/// Composite Simpson of (1/2 - s)^p tau_f(v0 + (v1 - v0) s) over [0, 1], p = 0 or 1.
double simpson(const DriveFriction& f, double v0, double v1, int power) {
  constexpr int kIntervals = 200000;
  const double h = 1.0 / kIntervals;
  double sum = 0.0;
  for (int i = 0; i <= kIntervals; ++i) {
    const double s = i * h;
    const double weight = (i == 0 || i == kIntervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    sum += weight * (power == 0 ? 1.0 : 0.5 - s) * f.torque(v0 + (v1 - v0) * s);
  }
  return sum * h / 3.0;
}

TEST(DriveFriction, SlopeMatchesCentralDifferences) {
  const double step = std::sqrt(std::numeric_limits<double>::epsilon()) * 1e-2;
  for (const double v : {-0.5, -0.02, -3e-3, 0.0, 1e-4, 7e-3, 0.05, 2.0}) {
    const double difference =
        (kFriction.torque(v + step) - kFriction.torque(v - step)) / (2 * step);
    EXPECT_NEAR(kFriction.slope(v), difference, 1e-6 * kFriction.slope(0.0)) << "v = " << v;
  }
}

TEST(DriveFriction, ViscousMeanAndMomentAreExact) {
  const DriveFriction viscous{0.02, 0.0, 0.0};
  double mean = 0.0, moment = 0.0;
  viscous.over_ramp(-0.3, 0.9, mean, moment);
  EXPECT_NEAR(mean, 0.02 * 0.3, 1e-16);
  EXPECT_NEAR(moment, -0.02 * 1.2 / 12.0, 1e-16);
}

TEST(DriveFriction, MeanAndMomentOverARampMatchQuadrature) {
  // (v0, v1): one sign, reversing early, late and in the middle, a sharp reversal, a ramp
  // ending at rest, at rest, and a constant velocity inside the tanh's width.
  const double ramps[][2] = {
      {0.05, 0.1}, {-0.03, 0.06}, {0.0873, 0.0028}, {0.0028, -0.084}, {-0.5, 0.5},
      {2.0, -1.0}, {0.02, 0.0},   {0.0, 0.0},       {4e-3, 4e-3},     {4e-3, 4e-3 + 1e-12},
  };
  for (const auto& ramp : ramps) {
    const double v0 = ramp[0], v1 = ramp[1];
    double mean = 0.0, moment = 0.0;
    kFriction.over_ramp(v0, v1, mean, moment);
    SCOPED_TRACE("ramp " + std::to_string(v0) + " -> " + std::to_string(v1));
    EXPECT_NEAR(mean, simpson(kFriction, v0, v1, 0), 1e-10);
    // The bound of the header: c / 256 at worst, and far less on a smooth ramp.
    EXPECT_NEAR(moment, simpson(kFriction, v0, v1, 1), kFriction.coulomb / 256.0);
  }
  // A sharp reversal in the middle: close to the step's moment -c / 4 (plus the viscous part),
  // within the bound.
  double mean = 0.0, moment = 0.0;
  kFriction.over_ramp(-0.5, 0.5, mean, moment);
  EXPECT_NEAR(mean, 0.0, 1e-15);
  EXPECT_NEAR(moment, -kFriction.coulomb / 4.0 - kFriction.viscous / 12.0, 0.03 * 0.3);
  // A smooth reversal (the tanh spread over the sample): within 1/64 of the moment, the share
  // the parts' sum misses of a force linear in s (1 / 8^2).
  kFriction.over_ramp(-0.03, 0.06, mean, moment);
  const double exact = simpson(kFriction, -0.03, 0.06, 1);
  EXPECT_NEAR(moment, exact, std::abs(exact) / 64.0);
}

}  // namespace
}  // namespace pgpc
