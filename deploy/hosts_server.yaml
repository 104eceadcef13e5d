# The simulated closed loop across two hosts through a Fast DDS Discovery Server (dds.discovery
# mode server): the launcher, or the units of deploy/run install-units, start `fastdds discovery
# -i 0 -l 192.168.10.11 -p 11811` on the host that has that address (external: true where one
# runs already). Fast DDS 2.9 has no secure discovery server (it came in 2.10), so DDS Security is
# off here, with a warning at start: use deploy/hosts_peers.yaml for a secure deployment across
# hosts. Otherwise as deploy/sim.yaml (paths relative to this file).
name: hosts_server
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
dds:
  domain_id: 42
  qos_profiles: qos/profiles.xml
  transport: udp         # across hosts: UDP only
  discovery: {mode: server, server: "192.168.10.11:11811"}
security: {enabled: false}   # Fast DDS 2.9: no secure discovery server
processes:
  trajectory_planner: {config: ../config/trajectories/default.yaml}
  gpc_controller:     {config: ../config/controllers/default.yaml}
  drive_allocator:    {config: ../config/controllers/default.yaml}
  plant:              {component: plant_simulator, config: ../config/plants/ideal.yaml}
