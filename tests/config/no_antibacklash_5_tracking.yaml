# Test tuning for the 5-drive test robot: antibacklash_5_tracking.yaml without antibacklash.
name: no_antibacklash_5_tracking
gpc: {criterion: tracking, design: two_step, solver: square_root, horizon: 10, lambda: 1.0e-12}
allocation: {method: min_norm, antibacklash: false}
