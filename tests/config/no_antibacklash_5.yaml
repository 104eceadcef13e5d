# Test tuning for the 5-drive test robot: antibacklash_5.yaml without antibacklash.
name: no_antibacklash_5
gpc: {criterion: paper, design: two_step, solver: square_root, horizon: 10, lambda: 1.0e-12}
allocation: {method: min_norm, antibacklash: false}
