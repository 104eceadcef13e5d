# The simulated closed loop across two hosts on a network without multicast, DDS Security on:
# every participant announces itself to the listed hosts' unicast discovery ports (dds.discovery
# mode peers). The same file on both hosts; each host starts its own processes (their units:
# deploy/run install-units, or build/bin/<component> --deploy FILE --out DIR). Replace the
# addresses with the hosts'. Otherwise as deploy/sim.yaml (paths relative to this file).
name: hosts_peers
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
  discovery: {mode: peers, peers: [192.168.10.11, 192.168.10.12]}   # both hosts' addresses
# DDS Security on, as everywhere (deploy/sim.yaml says what it does). Copy build/security to the
# other host, or make it there from the same CAs: both hosts need the same CAs.
security: {dir: ../build/security}
processes:
  trajectory_planner: {config: ../config/trajectories/default.yaml}
  gpc_controller:     {config: ../config/controllers/default.yaml}
  drive_allocator:    {config: ../config/controllers/default.yaml}
  plant:              {component: plant_simulator, config: ../config/plants/ideal.yaml}
