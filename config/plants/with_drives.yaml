# Plant profile "with_drives": the DAE (1) plus the drive and gear effects the controller's
# model (2) leaves out (the paper's last remark: the real robot "includes drives and gears"),
# for the laboratory-scale robot planar_4rrr (links of ~0.375 kg m^2 about the drive axis, a
# 200 W class servo with a 20:1 gear: rotor J ratio^2 = 5.6e-3 kg m^2 at the joint).
# Each effect has its own value; set it to 0 (or false) to switch it off. Illustrative, like the
# robot file. Units: SI; every drive quantity is at the JOINT (gear output side) unless it says
# otherwise. The small robots use with_drives_small.yaml.
#
# What the retuning for this robot took (measured with gpc_offline, fig5 settings, slow path):
#   - The gear stiffness. The first profile's 5e3 N m/rad puts the load resonance
#     sqrt(k / M_a) of this robot at 18 Hz, inside the controller's band: the loop diverged
#     (0.26 m). The rigid-body model (2) of the controller holds only where the gear's
#     antiresonance lies above the 50 Hz Nyquist frequency of Ts = 0.01 s: at 1e5 N m/rad
#     (82 Hz) the paper's law limit-cycles for every lambda from 1e-12 to 1e-9; 3e5 N m/rad
#     (142 Hz, a stiff harmonic drive or a short, stiff gearbox) is the softest gear tried on
#     which the fig5 tuning is stable.
#   - The play: 1 mrad (0.5 mm at the elbow of a 0.5 m link) made the motors rattle across it
#     even with antibacklash; 0.3 mrad (about 1 arcmin, a precision gear) is what is kept.
#   - Friction scaled to the torques (0.3 N m Coulomb, 2.5 % of the torque limit), so the
#     antibacklash preload (config/controllers/fig5.yaml, tau_min 0.5 N m) exceeds it.
#   - A 17-bit motor encoder (the 12-bit one of the small profile reads 38 um at the elbow).
#   - Not retuned for issue 10 (2026-12-22): the gear's static twist under the path's 6 N m,
#     tau / k = 2e-5 rad, 10 um at the end of a 0.5 m link, is what the motor-side encoders
#     cannot see (the 9.25 um estimate error without backlash and encoder effects). A stiffer
#     gear would hide it, but 3e5 N m/rad is already at the stiff end for this torque class
#     (a 12 N m precision gear, harmonic or planetary, is rather of the order of 1e4-1e5 N m/rad;
#     softer gears break the rigid-body controller, above). The controller compensates the twist
#     instead, from its own torque and the stiffness it declares (a controller's drive_model;
#     components/core/control/path_controller.hpp).
profile: with_drives
# RK4 sub-steps per sample Ts. The rotor J ratio^2 = 5.6e-3 kg m^2 on the gear spring rings at
# sqrt(k (1 + J/M_a) / J) = 7.4e3 1/s; RK4 is stable for |lambda| h <= 2.6, the plant rejects
# |lambda| h > 2: at Ts = 0.01 s that needs substeps >= 37; 40 gives |lambda| h = 1.84 (80
# sub-steps change the fig5 run's error by 0.1 um of 161 um).
substeps: 40
constraint:
  baumgarte_rate: 0.0         # Baumgarte rate a [1/s]; 0 while projecting (see ideal.yaml)
  projection: true            # project s and s' onto the constraints after every sub-step
  projection_tolerance: 1.0e-12  # |f(s)|_inf [m] at which the position projection stops
  drift_limit: 1.0e-9         # |f(s)| [m] beyond which step() reports constraint_drift
drives:
  # Rotor inertia from the robot description (arms[i].rotor_inertia, motor side), reflected
  # to the joint as J ratio^2 (1.4e-5 * 20^2 = 5.6e-3 kg m^2).
  rotor_inertia: true
  viscous_friction: 0.02      # b [N m s/rad]: tau_f = b v + c tanh(v / v_eps)
  coulomb_friction: 0.3       # c [N m]: the breakaway torque of the smooth Coulomb law
  # v_eps [rad/s]: width of the tanh; its slope c / (v_eps J ratio^2) = 5.4e3 1/s on the rotor
  # is a stiff mode too (inside the sub-step bound above).
  coulomb_velocity: 1.0e-2
  # Two-mass gear: the motor angle is its own state, coupled to q1 through the gear spring k
  # and damper d while the teeth touch.
  gear_stiffness: 3.0e5       # k [N m/rad]: antiresonance sqrt(k / M_a) = 894 1/s = 142 Hz
  gear_damping: 5.7           # d [N m s/rad]: 7 % of critical, 2 sqrt(k J ratio^2) = 82
  backlash: 3.0e-4            # total play [rad]: the motor moves +-0.15 mrad with no contact
encoder:
  # Counts per MOTOR revolution (17 bit); the joint resolution is 2 pi / (131072 * 20) =
  # 2.4e-6 rad, 1.2 um at the end of a 0.5 m link. The encoders read the motor (motor angle /
  # ratio) in the two-mass model.
  counts_per_revolution: 131072
  angle_noise: 2.0e-6         # standard deviation of the angle noise at the joint [rad]
  velocity_noise: 1.0e-3      # standard deviation of the velocity noise at the joint [rad/s]
  seed: 1                     # of the noise generator (std::mt19937_64): runs repeat exactly
