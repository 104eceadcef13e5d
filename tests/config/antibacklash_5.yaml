# Test tuning for the 5-drive test robot: the paper's Fig. 3b settings (criterion paper, lambda = 1e-12,
# antibacklash with tau_min 0.5 N m; signs alternating), with a second variant in the test
# that switches antibacklash off.
name: antibacklash_5
gpc: {criterion: paper, design: two_step, solver: square_root, horizon: 10, lambda: 1.0e-12}
allocation:
  method: min_norm
  antibacklash: true
  signs: [1, -1, 1, -1, 1]
  tau_min: 0.5
