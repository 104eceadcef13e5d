# The default controller (deploy/sim.yaml): the paper's two-step design and horizon, with what a
# robot needs beyond the paper (issues 9 and 10; components/core/control/path_controller.hpp):
#   criterion tracking: (9) plus the planned velocities at the samples, weight
#     q_v = (velocity_samples Ts)^2. (9) weighs the pose only at the samples, and with
#     lambda = 1e-12 its optimum swings the platform between them: the torques alternate at
#     50 Hz for as long as the robot rests. The velocity term removes that freedom.
#   observer: the generalized force the model lacks (friction, rotor inertia, an unknown
#     payload), estimated from the encoders and added to the free response f (offset-free).
# config/controllers/fig*.yaml keep `criterion: paper` for the reproduction of Figs. 3-5.
name: default
gpc:
  criterion: tracking    # tracking (default) | paper: the paper's (9) exactly
  velocity_samples: 0.2  # q_v = (0.2 Ts)^2: a velocity error weighs as the pose error it makes in Ts/5
  observer: {enabled: true, gain: 1.0}   # d^ corrected by the whole last innovation per sample
  design: two_step       # two_step: inputs FM, drives by (17) | direct: inputs are drive torques
  solver: square_root    # square_root (13)-(16), structured | square_root_dense | classical (11)
  horizon: 10            # N
  lambda: 1.0e-12        # weight of u^T u in (9); the root form stacks sqrt(lambda) I
  smoothing: 0.0         # weight of the input increments du^T du
allocation:
  method: min_norm       # (17) by the minimum-norm pseudo-inverse of R^T T
  antibacklash: false
