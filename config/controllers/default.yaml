# The default controller (deploy/sim.yaml): the paper's two-step design and horizon, with what a
# robot needs beyond the paper (issues 9 and 10; components/core/control/path_controller.hpp):
#   criterion tracking: (9) plus the planned velocities at the samples, weight
#     q_v = (velocity_samples Ts)^2. (9) weighs the pose only at the samples, and with
#     lambda = 1e-12 its optimum swings the platform between them: the torques alternate at
#     50 Hz for as long as the robot rests. The velocity term removes that freedom.
#   observer: the generalized force the model lacks (friction, rotor inertia, an unknown
#     payload), estimated from the encoders and added to the free response f (offset-free).
#     Its keys (components/core/control/disturbance_observer.hpp):
#       enabled          on under tracking, off under paper
#       gain             (0, 1]: the share of the last innovation taken per sample (1: deadbeat)
#       velocity_weight  [s] the velocity rows' weight in the fit of the force (1)
#       max_disturbance  [N, N m] bound of |d^_i| (0: none)
#       velocity_gain    (0, 1]: L of the fixed-gain velocity filter (1: the reading as it is)
#       force_trend      the force the model lacks moves with the generalized force the
#                        drives apply, d^ + D (F(k) - F(k-1)), D a mass-error gain per coordinate
#                        fitted online (an inertia error, a payload) and folded into the
#                        prediction's B; held where the drive model's friction is steep.
#                        trend_memory [s] the fit's time constant (1), force_trend_regularisation
#                        its eps [N^2] (1e-2).
#       acceleration_trend  the same on the planned acceleration, d^ + Theta (a(k) - a(k-1))
#                        (instead of force_trend; measured worse: README, issue 10);
#                        trend_regularisation its eps (1e-12).
#       velocity_noise, disturbance_noise  the Kalman form: a steady-state Kalman filter of
#                        the velocity and the force, its gain from the encoders' velocity noise
#                        at the joint [rad/s, std] and the change of the force's acceleration
#                        per sample [rad/s^2, std]; instead of gain and velocity_gain. Both or
#                        neither. A geared robot with play: {velocity_noise: 1.0e-3,
#                        disturbance_noise: 0.05} on the with_drives encoders (README, issue 10).
#   drive_model (optional, none here: the ideal plant's rigid drives): what the controller
#     assumes of its own drives at the joints, from their datasheet, never from the plant
#     (components/core/control/path_controller.hpp):
#       gear_stiffness   k [N m/rad]: the drive angles are read as q1_encoder - tau(k-1) / k
#                        (the gear's static twist, invisible to motor-side encoders)
#       viscous_friction, coulomb_friction, coulomb_velocity  b [N m s/rad], c [N m], v_eps
#                        [rad/s] of tau_f = b v + c tanh(v / v_eps) at the plan's drive
#                        velocity: a known force of the prediction (its mean and first moment
#                        over the coming sample; the observer predicts its change), and with
#                        gear_stiffness the twist read as (tau(k-1) - tau_f) / k and its rate
#                        (needs the observer and tracking).
#     The with_drives plant's drives: {gear_stiffness: 3.0e5, viscous_friction: 0.02,
#     coulomb_friction: 0.3, coulomb_velocity: 1.0e-2} (README, issue 10).
# config/controllers/fig*.yaml keep `criterion: paper` for the reproduction of Figs. 3-5.
name: default
gpc:
  criterion: tracking    # tracking (default) | paper: the paper's (9) exactly
  velocity_samples: 0.2  # q_v = (0.2 Ts)^2: a velocity error weighs as the pose error it makes in Ts/5
  observer: {enabled: true, gain: 1.0, force_trend: true}   # deadbeat d^, plus its trend
  design: two_step       # two_step: inputs FM, drives by (17) | direct: inputs are drive torques
  solver: square_root    # square_root (13)-(16), structured | square_root_dense | classical (11)
  horizon: 10            # N
  lambda: 1.0e-12        # weight of u^T u in (9); the root form stacks sqrt(lambda) I
  smoothing: 0.0         # weight of the input increments du^T du
allocation:
  method: min_norm       # (17) by the minimum-norm pseudo-inverse of R^T T
  antibacklash: false
