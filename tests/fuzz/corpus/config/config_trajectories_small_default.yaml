# Trajectory for the SMALL robots (planar_4rrr_small, planar_3rrr): the first shipped default,
# within +-0.025 m and +-0.15 rad of home (the laboratory robot's default.yaml is this path
# scaled by 10). In the spirit of the paper's Fig. 2: continuous position, velocity, acceleration.
#
# Format (read by load_trajectory_config, strict: unknown keys are errors):
#   name: <text>
#   start: [x, y, phi]            # dof entries ([x, y] for a point platform)
#   time_law: quintic|septic      # optional, default quintic (C2); septic is C3
#   segments:                     # each starts where the previous one ended, rest to rest
#     - {type: line, to: [x, y, phi], duration: T}
#     - {type: arc, center: [cx, cy], sweep: rad, duration: T, phi_to: rad}
#           # circle about center through the segment's start, sweep > 0 counter-clockwise;
#           # phi_to optional (3 DOF only), default keeps phi
#     - {type: waypoints, points: [[x, y, phi], ...], duration: T}
#           # natural cubic spline through the start and the points (chord-length knots)
#     - {type: dwell, duration: T}
name: small_default
start: [0.0, 0.0, 0.0]
time_law: quintic
segments:
  # out along +x
  - {type: line, to: [0.025, 0.0, 0.0], duration: 0.8}
  # quarter circle about home, counter-clockwise, turning the platform to phi = +0.15 rad
  - {type: arc, center: [0.0, 0.0], sweep: 1.5707963, phi_to: 0.15, duration: 1.2}
  # rotation in place to phi = -0.15 rad
  - {type: line, to: [0.0, 0.025, -0.15], duration: 0.8}
  # a smooth loop through the other quadrants
  - {type: waypoints, duration: 2.0,
     points: [[-0.02, 0.01, -0.1], [-0.015, -0.02, 0.0], [0.01, -0.015, 0.05]]}
  # back home, and rest there
  - {type: line, to: [0.0, 0.0, 0.0], duration: 0.6}
  - {type: dwell, duration: 0.3}
