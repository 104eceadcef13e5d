# Direct design (paper section 3): the GPC inputs are the four drive torques themselves, and
# the allocator only checks and limits them. lambda > 0 keeps G^T G + lambda I regular.
name: direct
gpc:
  criterion: paper       # the paper's (9) exactly, no observer (default: tracking; default.yaml)
  design: direct
  solver: square_root
  horizon: 10
  lambda: 1.0e-12
  smoothing: 0.0
allocation:
  method: min_norm
  antibacklash: false
