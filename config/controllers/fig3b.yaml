# The paper's Fig. 3b: as Fig. 3a, with the antibacklash condition: every drive keeps the sign
# of its torque, with a margin, by a preload in the null space of R^T T.
name: fig3b
gpc:
  criterion: paper       # the paper's (9) exactly, no observer (default: tracking; default.yaml)
  design: two_step
  solver: square_root
  horizon: 10
  lambda: 1.0e-12
  smoothing: 0.0
allocation:
  method: min_norm
  antibacklash: true
  signs: [1, -1, 1, -1]  # per drive: the sign each torque keeps
  tau_min: 0.5           # margin [N m]: |u_i| >= tau_min with the configured sign (~4 % of 12 N m)
  # The preload's change per drive and sample [N m] (default 2 tau_min; 0: unbounded). Where not
  # every sign margin can hold, the allocator keeps the largest smallest margin (and names the
  # drives below it) instead of dropping the preload at once, and the bound makes that a ramp.
  max_preload_step: 1.0
