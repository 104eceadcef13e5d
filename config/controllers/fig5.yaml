# The paper's Fig. 5/6: the real-time run on a robot with drives and gears. N = 10,
# lambda = 1e-10, Ts = 0.01 s, slow trajectory; run on the `with_drives` plant profile of the
# laboratory-scale robot (config/plants/with_drives.yaml).
#
# Why antibacklash and smoothing are on here: with motor-side encoders and gear play, the plain
# lambda = 1e-10 law limit-cycles in the play (the motors rattle across it, the torques go
# bang-bang at the limits: gpc_offline on deploy/paper/fig5.yaml with both off). Keeping every
# drive's torque sign (the preload holds the teeth in contact) with a small increment penalty
# gives a stable loop, with larger errors than the ideal plant, which is the paper's
# observation for Fig. 6. Retuned for the laboratory robot (2026-12-15, gpc_offline, slow path):
#   tau_min 0.5 N m: above the gear's Coulomb friction (0.3 N m), so the gear torque keeps its
#     sign (0.1 N m, the small robot's value, lets friction open the play);
#   smoothing 1e-9: the small robot's 1e-7 costs 417 um on the ideal plant here (the forces are
#     ~100x larger, the same weight is a much stiffer increment penalty); 1e-9 gives 4.3 um
#     ideal and 161 um with drives; 0 lets the increments reach 7 N m.
name: fig5
gpc:
  criterion: paper       # the paper's (9) exactly, no observer (default: tracking; default.yaml)
  design: two_step
  solver: square_root
  horizon: 10
  lambda: 1.0e-10
  smoothing: 1.0e-9
allocation:
  method: min_norm
  antibacklash: true
  signs: [1, -1, 1, -1]
  tau_min: 0.5           # [N m]: above the gear's Coulomb friction, keeps the teeth in contact
  preference: previous
  preload_relaxation: 0.1   # [s] the preferred preload relaxes toward the minimum norm (no wind-up)
  # The preload's change per drive and sample [N m] (default 2 tau_min; 0: unbounded). Where not
  # every sign margin can hold, the allocator keeps the largest smallest margin (and names the
  # drives below it) instead of dropping the preload at once, and the bound makes that a ramp.
  max_preload_step: 1.0
