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
robot: ../config/robots/planar_4rrr.yaml
dds:
  domain_id: 42
  qos_profiles: qos/profiles.xml
  transport: shm         # shm (shared memory and UDP loopback) | udp (UDP only, e.g. across hosts)
processes:
  trajectory_planner: {config: ../config/trajectories/default.yaml}
  gpc_controller:     {config: ../config/controllers/fig5.yaml}
  drive_allocator:    {config: ../config/controllers/fig5.yaml}
  plant:
    component: hardware_bridge
    config: ../config/hardware/bridge.yaml
    stand_in: {component: drive_emulator, config: ../config/hardware/emulator.yaml}
