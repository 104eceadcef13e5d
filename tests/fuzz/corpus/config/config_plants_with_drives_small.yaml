# Plant profile "with_drives_small": the drive and gear effects for the SMALL robots
# (planar_4rrr_small, planar_3rrr, planar_point_3rr: rotor J ratio^2 = 4e-4 kg m^2 on links of
# ~0.012 kg m^2), the first shipped with_drives profile. On the laboratory-scale robot it
# diverges (0.26 m error, fig5_small on the slow path: its 5e3 N m/rad gear puts the load
# resonance at 18 Hz, inside the loop's band); config/plants/with_drives.yaml is the one
# retuned for that robot.
# Plausible laboratory values for small DC servo drives with a 20:1 gear (illustrative).
# Units: SI; every drive quantity is at the JOINT (gear output side) unless it says otherwise.
profile: with_drives
# RK4 sub-steps per sample Ts. The drives are stiff: the rotor J ratio^2 = 4e-4 kg m^2 on the
# gear spring rings at 3.6e3 1/s, and in the backlash gap the friction slope c / v_eps damps it
# at 3.75e3 1/s. RK4 is stable for |lambda| h <= 2.6; the plant rejects |lambda| h > 2, so at
# Ts = 0.01 s it needs h <= 5.3e-4 s, substeps >= 19 (13 measurably fail, 14 still work).
# 40 (h = 2.5e-4 s, |lambda| h = 0.94) leaves margin and resolves the gear resonance.
# Cost: about 0.6 ms per sample on planar_4rrr.
substeps: 40
constraint:
  baumgarte_rate: 0.0         # Baumgarte rate a [1/s]; 0 while projecting (see ideal.yaml)
  projection: true            # project s and s' onto the constraints after every sub-step
  projection_tolerance: 1.0e-12  # |f(s)|_inf [m] at which the position projection stops
  drift_limit: 1.0e-9         # |f(s)| [m] beyond which step() reports constraint_drift
drives:
  # Rotor inertia from the robot description (arms[i].rotor_inertia, motor side), reflected
  # to the joint as J ratio^2 (1e-6 * 20^2 = 4e-4 kg m^2 for the shipped robots).
  rotor_inertia: true
  viscous_friction: 1.0e-3    # b [N m s/rad]: tau_f = b v + c tanh(v / v_eps)
  coulomb_friction: 0.015     # c [N m]: the breakaway torque of the smooth Coulomb law
  # v_eps [rad/s]: width of the tanh. Smaller is closer to a true stick, but its slope c/v_eps
  # on the rotor is a stiff mode (c / (v_eps J ratio^2) = 3.75e3 1/s here, inside the bound).
  coulomb_velocity: 1.0e-2
  # Two-mass gear (k > 0): the motor angle is its own state, coupled to q1 through the gear
  # spring k and damper d while the teeth touch; 0 would make the gear rigid.
  gear_stiffness: 5.0e3       # k [N m/rad]
  gear_damping: 0.2           # d [N m s/rad]: about 7 % of critical, 2 sqrt(k J ratio^2) = 2.8
  backlash: 1.0e-3            # total play [rad]: the motor moves +-0.5 mrad with no contact
encoder:
  # Counts per MOTOR revolution; the joint resolution is 2 pi / (4096 * 20) = 7.7e-5 rad.
  # The encoders read the motor (motor angle / ratio) in the two-mass model, q1 otherwise.
  counts_per_revolution: 4096
  angle_noise: 1.0e-5         # standard deviation of the angle noise at the joint [rad]
  velocity_noise: 1.0e-3      # standard deviation of the velocity noise at the joint [rad/s]
  seed: 1                     # of the noise generator (std::mt19937_64): runs repeat exactly
