# The simulated closed loop: four processes over DDS, the plant simulator as the robot.
# Paths are relative to this file. The laboratory-scale robot (config/robots/planar_4rrr.yaml).
name: fig3a
Ts: 0.01                 # sample period [s]
timing: lockstep         # lockstep (deterministic, as fast as the machine allows) | realtime
command_timeout: 0.05    # realtime: no command for this long -> zero torque, fault [s]
robot: ../../config/robots/planar_4rrr.yaml
dds:
  domain_id: 42
  qos_profiles: ../qos/profiles.xml
  transport: shm         # shm (shared memory and UDP loopback) | udp (UDP only, e.g. across hosts)
# DDS Security on (deploy/sim.yaml says what it does); files made by the launcher on first use.
security: {dir: ../../build/security}
processes:
  trajectory_planner: {config: ../../config/trajectories/default.yaml}
  gpc_controller:     {config: ../../config/controllers/fig3a.yaml}
  drive_allocator:    {config: ../../config/controllers/fig3a.yaml}
  plant:              {component: plant_simulator, config: ../../config/plants/ideal.yaml}
