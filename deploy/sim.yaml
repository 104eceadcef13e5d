# The simulated closed loop: four processes over DDS, the plant simulator as the robot.
# Paths are relative to this file. deploy/hardware.yaml differs in the `plant` entry (the
# hardware bridge and its stand-in), `timing: realtime` and the fig5 tuning (it says why).
name: sim
Ts: 0.01                 # sample period [s]
timing: lockstep         # lockstep (deterministic, as fast as the machine allows) | realtime
command_timeout: 0.05    # realtime: no command for this long -> zero torque, fault [s]
robot: ../config/robots/planar_4rrr.yaml   # the laboratory-scale robot
# Supervision (on by default; `enabled: false` turns it off, with a warning at start): CiA 402's
# following-error window on the platform pose estimated from the encoders, against w(k). Outside
# it for `time` faults the run: FAULT naming the sample and the error, zero torque (simulator) or
# quick stop (bridge) to the end, non-zero exit. Well above the paper deployments' errors (Fig. 4
# of this robot: about 1.2 mm).
following_error: {position: 0.02, orientation: 0.1, time: 0.05}   # [m], [rad], [s]
# A run whose allocations hit the torque limits in more than this share of its samples fails.
limit_hit_share: 0.05
# Lockstep scheduling: `priority` 1..98 runs every process of a lockstep run, the recorder too, at
# SCHED_FIFO (root or CAP_SYS_NICE): on the 2-vCPU VM 33.9x real time instead of 20.7x (security
# on: 20.1x instead of 16.4x), but the run then takes the machine while it lasts. 0: normal.
lockstep: {priority: 0}
dds:
  domain_id: 42
  qos_profiles: qos/profiles.xml
  transport: shm         # shm (shared memory and UDP loopback) | udp (UDP only, e.g. across hosts)
# DDS Security (on by default; `enabled: false` turns it off, with a warning at start): every
# component authenticates with its certificate, acts only within its signed permissions (only the
# allocator writes drive_command, ...), and everything on the wire is encrypted. `dir` holds the
# CAs, certificates, keys, governance and permissions; deploy/security/make_security makes and
# renews them there (the launcher runs it at every start). Outside git: keys are never committed.
security: {dir: ../build/security}
processes:
  trajectory_planner: {config: ../config/trajectories/default.yaml}
  gpc_controller:     {config: ../config/controllers/default.yaml}
  drive_allocator:    {config: ../config/controllers/default.yaml}
  plant:              {component: plant_simulator, config: ../config/plants/ideal.yaml}
