#pragma once
// The drive model's friction at a joint (a controller's declared `drive_model`, never the
// plant's): tau_f(v) = b v + c tanh(v / v_eps) [N m], v the drive velocity [rad/s], and what
// the prediction needs of it over one sample on the plan's velocity ramp, v(s) = v0 + (v1 -
// v0) s, s in [0, 1] (path_controller.hpp says how each enters):
//   mean    integral of tau_f(v(s)) ds
//           = b (v0 + v1) / 2 + c v_eps (ln cosh(v1 / v_eps) - ln cosh(v0 / v_eps)) / (v1 - v0)
//   moment  integral of (1/2 - s) tau_f(v(s)) ds
//           = -b (v1 - v0) / 12 + the Coulomb part's (below, drive_friction.cpp)
// A drive reversing within the sample (the tanh's width 2 v_eps passes in a few ms) has a mean
// that is not tau_f of the mean velocity, and a moment: its force changes sign within the sample.

namespace pgpc {

struct DriveFriction {
  double viscous = 0.0;           ///< b [N m s/rad]
  double coulomb = 0.0;           ///< c [N m]
  double coulomb_velocity = 0.0;  ///< v_eps [rad/s] (> 0 with c > 0)

  /// tau_f(v) [N m].
  double torque(double v) const noexcept;
  /// tau_f'(v) = b + (c / v_eps) (1 - tanh^2(v / v_eps)) [N m s/rad].
  double slope(double v) const noexcept;
  /// The mean and the first moment above over the ramp from v0 to v1 [N m]. The Coulomb part's
  /// moment is summed from its exact means over 8 equal parts of the sample, each weighed by
  /// (1/2 - s) at its middle: off by at most c / 256 (a tanh step inside one part), against the
  /// c / 4 of a step in the middle of the sample, and by 1/64 of the moment where tau_f is
  /// nearly linear over the sample (the share the parts miss of a linear force). No heap
  /// allocation.
  void over_ramp(double v0, double v1, double& mean, double& moment) const noexcept;
};

}  // namespace pgpc
