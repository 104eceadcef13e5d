# Planar 4-RRR parallel robot: rigid platform (3 DOF: x, y, phi), four actuated arms, so one
# drive is redundant, as the laboratory robot of the paper (Belda, Fig. 1).
# The paper publishes no dimensions: these values are ILLUSTRATIVE, chosen for a laboratory
# scale (0.5 m square base, links of 0.2 m, link masses under a kilogram). Horizontal robot.
# Units: SI (m, kg, kg m^2, rad, N m). Frame W: origin at the base centre, z out of the plane.
name: planar_4rrr
platform: {kind: rigid, mass: 0.5, inertia: 8.3e-4}
gravity: [0.0, 0.0]
home: [0.0, 0.0, 0.0]
characteristic_length: 0.1     # makes R_q1's rotation column commensurate [m]
margins: {leg_singularity: 0.15, actuation_singularity: 0.02}
arm_defaults:
  l1: 0.2                       # proximal A->B [m]
  l2: 0.2                       # distal B->C [m]
  m1: 0.3                       # [kg]
  m2: 0.2
  r1: 0.1                       # centre of mass from the link's first joint [m]
  r2: 0.1
  I1: 1.0e-3                    # about the centre of mass [kg m^2]
  I2: 6.7e-4
  elbow: 1                      # inverse-kinematics branch
  rotor_inertia: 1.0e-6         # motor side [kg m^2]; reflected: J * ratio^2 = 4e-4
  gear_ratio: 20.0
  torque_limit: 2.0             # at the joint [N m]
arms:
  - {base: [-0.25, -0.25], attachment: [-0.05, -0.05]}
  - {base: [ 0.25, -0.25], attachment: [ 0.05, -0.05]}
  - {base: [ 0.25,  0.25], attachment: [ 0.05,  0.05]}
  - {base: [-0.25,  0.25], attachment: [-0.05,  0.05]}
