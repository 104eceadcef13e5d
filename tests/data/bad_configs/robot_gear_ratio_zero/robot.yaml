# Planar 4-RRR parallel robot, SMALL (the first shipped robot): rigid platform (3 DOF), four
# drives, one redundant. A 0.5 m square base, 0.2 m links and sub-kilogram masses: its torques
# are ~0.05 N m on the +-25 mm path small_default.yaml, too small to show the paper's magnitudes
# (config/robots/planar_4rrr.yaml is the laboratory-scale robot that does). It stays for the
# tests whose run time matters (realtime, hardware, the DDS process tests), with
# small_default.yaml / small_short.yaml and config/plants/with_drives_small.yaml.
# ILLUSTRATIVE values (the paper publishes none). Horizontal robot.
# Units: SI (m, kg, kg m^2, rad, N m). Frame W: origin at the base centre, z out of the plane.
name: planar_4rrr_small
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
  gear_ratio: 0
  torque_limit: 2.0             # at the joint [N m]
  encoder_counts: 4096          # per motor revolution: a joint step of 7.7e-5 rad
arms:
  - {base: [-0.25, -0.25], attachment: [-0.05, -0.05]}
  - {base: [ 0.25, -0.25], attachment: [ 0.05, -0.05]}
  - {base: [ 0.25,  0.25], attachment: [ 0.05,  0.05]}
  - {base: [-0.25,  0.25], attachment: [-0.05,  0.05]}
