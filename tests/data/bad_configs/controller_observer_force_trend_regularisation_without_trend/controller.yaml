# The paper's Fig. 3a: four actuators unlimited. Ts = 0.01 s (deployment file), N = 10,
# lambda = 1e-12. Paper: max error 1 um.
name: fig3a
gpc:
  criterion: tracking
  observer: {force_trend_regularisation: 1.0}       # the paper's (9) exactly, no observer (default: tracking; default.yaml)
  design: two_step       # two_step: inputs FM, drives by (17) | direct: inputs are drive torques
  solver: square_root    # square_root (13)-(16), structured | square_root_dense | classical (11)
  horizon: 10            # N
  lambda: 1.0e-12        # weight of u^T u in (9); the root form stacks sqrt(lambda) I
  smoothing: 0.0         # weight of the input increments du^T du
allocation:
  method: min_norm       # (17) by the minimum-norm pseudo-inverse of R^T T
  antibacklash: false
