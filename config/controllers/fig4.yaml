# The paper's Fig. 4: smoothing of the actuator trends. N = 10, lambda = 5e-8, plus a penalty
# on the input increments. Paper: max error 2.02 mm.
name: fig4
gpc:
  criterion: paper       # the paper's (9) exactly, no observer (default: tracking; default.yaml)
  design: two_step
  solver: square_root
  horizon: 10
  lambda: 5.0e-8
  smoothing: 5.0e-8      # weight of du^T du [1/N^2 in the units of (9)]
allocation:
  method: min_norm
  antibacklash: false
  preference: previous   # the null-space part follows the last torques (smooth preload)
