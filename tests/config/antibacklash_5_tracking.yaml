# Test tuning for the 5-drive test robot: antibacklash_5.yaml under the tracking criterion (the
# default's, observer on), with the preload's rate bound ranked above the margins. Without
# rate_before_margins the largest torque step is 2.001x that of no_antibacklash_5_tracking.yaml:
# where the margins need a faster preload the allocator drops the rate bound for a sample.
name: antibacklash_5_tracking
gpc: {criterion: tracking, design: two_step, solver: square_root, horizon: 10, lambda: 1.0e-12}
allocation:
  method: min_norm
  antibacklash: true
  signs: [1, -1, 1, -1, 1]
  tau_min: 0.5
  max_preload_step: 1.0
  rate_before_margins: true
