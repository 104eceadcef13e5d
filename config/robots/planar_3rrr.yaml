# Planar 3-RRR parallel robot: rigid platform (3 DOF), three drives, not redundant.
# ILLUSTRATIVE laboratory-scale values (the paper publishes none). Horizontal robot. SI units.
# Bases on a circle of 0.3 m at 90, 210 and 330 degrees; attachments on a circle of 0.06 m.
name: planar_3rrr
platform: {kind: rigid, mass: 0.4, inertia: 7.0e-4}
gravity: [0.0, 0.0]
home: [0.0, 0.0, 0.0]
characteristic_length: 0.1
margins: {leg_singularity: 0.15, actuation_singularity: 0.02}
arm_defaults:
  l1: 0.2
  l2: 0.2
  m1: 0.3
  m2: 0.2
  r1: 0.1
  r2: 0.1
  I1: 1.0e-3
  I2: 6.7e-4
  elbow: 1
  rotor_inertia: 1.0e-6
  gear_ratio: 20.0
  torque_limit: 2.0
  encoder_counts: 4096
arms:
  - {base: [ 0.0,         0.3 ], attachment: [ 0.0,          0.06]}
  - {base: [-0.25980762, -0.15], attachment: [-0.05196152, -0.03]}
  - {base: [ 0.25980762, -0.15], attachment: [ 0.05196152, -0.03]}
