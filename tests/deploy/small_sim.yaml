# Test deployment: the SMALL robot (planar_4rrr_small) on the short path, Fig. 3a settings, ideal
# plant, lockstep. For the process tests whose run time matters (realtime runs take the path's
# duration in wall time: 2.5 s here against 5.7 s for the default path). Tests copy it with
# their own domain, timing and files (tests/integration/support/run_files.hpp).
name: small_sim
Ts: 0.01
timing: lockstep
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
  gpc_controller:     {config: ../../config/controllers/fig3a.yaml}
  drive_allocator:    {config: ../../config/controllers/fig3a.yaml}
  plant:              {component: plant_simulator, config: ../../config/plants/ideal.yaml}
