#pragma once
// Rest-to-rest time laws sigma(tau) on the normalised time tau = (t - t0) / T in [0, 1].
//
// Each path segment is traversed as p(sigma(tau)), so the law fixes how smooth the motion is:
//   quintic  sigma = 10 tau^3 - 15 tau^4 + 6 tau^5                   (C2: velocity and
//            acceleration vanish at both ends, jerk does not)
//   septic   sigma = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7       (C3: jerk vanishes too)
// Both are monotone on [0, 1] with sigma(0) = 0 and sigma(1) = 1.

#include <algorithm>

namespace pgpc {

enum class TimeLaw { kQuintic, kSeptic };

/// sigma and its first two derivatives with respect to tau (not t: divide by T and T^2).
struct TimeLawSample {
  double sigma = 0.0;
  double dsigma = 0.0;   ///< d sigma / d tau
  double ddsigma = 0.0;  ///< d^2 sigma / d tau^2
};

/// Evaluates the law at tau, clamped to [0, 1] (the motion rests outside the segment).
inline TimeLawSample evaluate_time_law(TimeLaw law, double tau) noexcept {
  const double u = std::clamp(tau, 0.0, 1.0);
  const double u2 = u * u;
  const double u3 = u2 * u;
  TimeLawSample out;
  if (law == TimeLaw::kQuintic) {
    out.sigma = u3 * (10.0 + u * (-15.0 + 6.0 * u));
    out.dsigma = u2 * (30.0 + u * (-60.0 + 30.0 * u));
    out.ddsigma = u * (60.0 + u * (-180.0 + 120.0 * u));
  } else {
    out.sigma = u3 * u * (35.0 + u * (-84.0 + u * (70.0 - 20.0 * u)));
    out.dsigma = u3 * (140.0 + u * (-420.0 + u * (420.0 - 140.0 * u)));
    out.ddsigma = u2 * (420.0 + u * (-1680.0 + u * (2100.0 - 840.0 * u)));
  }
  return out;
}

}  // namespace pgpc
