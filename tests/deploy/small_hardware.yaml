# Test deployment: deploy/hardware.yaml on the SMALL robot (planar_4rrr_small) and the short
# path: the hardware bridge with the drive emulator as stand-in (with_drives_small.yaml),
# realtime, the small robot's fig5 tuning. For the hardware tests, whose run time is the path's
# duration in wall time.
name: small_hardware
Ts: 0.01
timing: realtime
command_timeout: 0.05
robot: ../../config/robots/planar_4rrr_small.yaml
dds:
  domain_id: 42
  qos_profiles: ../../deploy/qos/profiles.xml
  transport: shm
# DDS Security (on by default; `enabled: false` turns it off, with a warning at start): every
# component authenticates with its certificate, acts only within its signed permissions (only the
# allocator writes drive_command, ...), and everything on the wire is encrypted. `dir` holds the
# CAs, certificates, keys, governance and permissions; deploy/security/make_security makes and
# renews them there (the launcher runs it at every start). Outside git: keys are never committed.
security: {dir: ../../build/security}
processes:
  trajectory_planner: {config: ../../config/trajectories/small_short.yaml}
  gpc_controller:     {config: ../../config/controllers/fig5_small.yaml}
  drive_allocator:    {config: ../../config/controllers/fig5_small.yaml}
  plant:
    component: hardware_bridge
    config: ../../config/hardware/bridge.yaml
    stand_in: {component: drive_emulator, config: small_emulator.yaml}
