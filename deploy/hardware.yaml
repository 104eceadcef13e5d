# The closed loop on the robot's drives: four processes over DDS and the hardware bridge in
# the plant's place; here the drive_emulator (a separate process the launcher starts first,
# as the stand_in) plays the drives. Paths are relative to this file.
# Differences from deploy/sim.yaml:
#   1. the `plant` entry: hardware_bridge with its own config, and the stand-in for the drives
#      (remove `stand_in` and set `drives` in bridge.yaml for a real drive controller);
#   2. `timing: realtime`: the drives run in wall-clock time, they cannot wait for a command as
#      lockstep would (the bridge refuses lockstep);
#   3. the controller tuning fig5, the one for a plant with drives and gears (the drives'
#      rotor inertia, friction and backlash are what the emulator moves).
name: hardware
Ts: 0.01                 # sample period [s]
timing: realtime         # the hardware is realtime (see difference 2 above)
command_timeout: 0.05    # no command for this long -> quick stop on every drive, fault [s]
# Realtime hygiene of the loop processes: SCHED_FIFO priority (root or CAP_SYS_NICE), memory
# locked as it is touched, and the loop processes' CPUs (absent: not pinned; processes.<name>.cpus
# overrides the list for one process). On a dedicated controller PC, isolate a CPU and name it.
realtime: {priority: 40, lock_memory: true}
robot: ../config/robots/planar_4rrr.yaml   # the laboratory-scale robot
# Supervision (on by default; `enabled: false` turns it off, with a warning at start): CiA 402's
# following-error window on the platform pose estimated from the encoders, against w(k). Outside
# it for `time` faults the run: FAULT naming the sample and the error, zero torque (simulator) or
# quick stop (bridge) to the end, non-zero exit. Well above the paper deployments' errors (Fig. 4
# of this robot: about 1.2 mm).
following_error: {position: 0.02, orientation: 0.1, time: 0.05}   # [m], [rad], [s]
# A run whose allocations hit the torque limits in more than this share of its samples fails.
limit_hit_share: 0.05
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
  gpc_controller:     {config: ../config/controllers/fig5.yaml}
  drive_allocator:    {config: ../config/controllers/fig5.yaml}
  plant:
    component: hardware_bridge
    config: ../config/hardware/bridge.yaml
    stand_in: {component: drive_emulator, config: ../config/hardware/emulator.yaml}
