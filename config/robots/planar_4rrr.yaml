# Planar 4-RRR parallel robot of LABORATORY SCALE, the default: rigid platform (3 DOF: x, y, phi),
# four actuated arms, so one drive is redundant, as the laboratory robot of the paper (Belda,
# Fig. 1: a horizontal planar robot with four drives, about a metre across).
# The paper publishes neither its dimensions nor its masses: these values are ILLUSTRATIVE,
# chosen so that the robot is of that laboratory model's size and the paper's magnitudes come
# out (Fig. 3a about 1 um at lambda = 1e-12, Fig. 4 about 2 mm at lambda = 5e-8):
#   - a 1.25 m square base, links of 0.5 m, a 0.25 m platform: the small robot
#     (planar_4rrr_small.yaml) scaled by 2.5 in length;
#   - link masses of 1-1.5 kg, a 2.5 kg platform (x5), inertias of uniform rods and plates
#     (x 5 x 2.5^2);
#   - drives: a 200 W class servo (rotor 1.4e-5 kg m^2, about 1.9 N m peak) behind a 20:1 gear
#     gives 12 N m at the joint; the default trajectory needs about 6 N m at its peak.
# Measured (gpc_offline, ideal plant, config/trajectories/default.yaml): Fig. 3a 0.81 um,
# Fig. 4 1.18 mm (deploy/paper/fig3a.yaml, fig4.yaml; REPORT.md sets them beside the paper).
# Horizontal robot. Units: SI (m, kg, kg m^2, rad, N m). Frame W: origin at the base centre,
# z out of the plane.
name: planar_4rrr
platform: {kind: rigid, mass: 2.5, inertia: 2.6e-2}   # a 2.5 kg plate of about 0.35 m
gravity: [0.0, 0.0]
home: [0.0, 0.0, 0.0]          # checked: reachable and inside the margins below
characteristic_length: 0.25    # makes R_q1's rotation column commensurate [m]
margins: {leg_singularity: 0.15, actuation_singularity: 0.02}
arm_defaults:
  l1: 0.5                       # proximal A->B [m]
  l2: 0.5                       # distal B->C [m]
  m1: 1.5                       # [kg]
  m2: 1.0
  r1: 0.25                      # centre of mass from the link's first joint [m]
  r2: 0.25
  I1: 3.125e-2                  # about the centre of mass [kg m^2]: m l^2 / 12
  I2: 2.08e-2
  elbow: 1                      # inverse-kinematics branch
  rotor_inertia: 1.4e-5         # motor side [kg m^2]; reflected: J * ratio^2 = 5.6e-3
  gear_ratio: 20.0
  torque_limit: 12.0            # at the joint [N m]
  encoder_counts: 131072        # per motor revolution (17 bit): a joint step of 2.4e-6 rad
arms:
  - {base: [-0.625, -0.625], attachment: [-0.125, -0.125]}
  - {base: [ 0.625, -0.625], attachment: [ 0.125, -0.125]}
  - {base: [ 0.625,  0.625], attachment: [ 0.125,  0.125]}
  - {base: [-0.625,  0.625], attachment: [-0.125,  0.125]}
