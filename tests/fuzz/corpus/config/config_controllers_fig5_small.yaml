# The paper's Fig. 5/6 on the SMALL robot (planar_4rrr_small with with_drives_small.yaml, the
# hardware tests' deployment): N = 10, lambda = 1e-10, Ts = 0.01 s, small_slow trajectory.
#
# Why antibacklash and smoothing are on here: on the with_drives plant (1 mrad gear play,
# motor-side encoders) the plain lambda = 1e-10 law limit-cycles in the play: the motors
# rattle across it at the Nyquist frequency, the torques saturate at +-2 N m, error ~1.3 mm
# (gpc_offline, 2026-12-14; no lambda from 1e-10 to 1e-6 fixed it, removing the backlash
# did: 22 um). Keeping every drive's torque sign (the preload holds the teeth in contact)
# with a small increment penalty gives a stable loop, with larger errors than the ideal
# plant, which is the paper's observation for Fig. 6.
name: fig5_small
gpc:
  criterion: paper       # the paper's (9) exactly, no observer (default: tracking; default.yaml)
  design: two_step
  solver: square_root
  horizon: 10
  lambda: 1.0e-10
  smoothing: 1.0e-7
allocation:
  method: min_norm
  antibacklash: true
  signs: [1, -1, 1, -1]
  tau_min: 0.1           # [N m]: enough preload to stay out of the 1 mrad play
  preference: previous
