name: bad
Ts: 0.01
timing: lockstep
command_timeout: 0.05
robot: ../../../../config/robots/planar_4rrr_small.yaml
dds:
  domain_id: 42
  qos_profiles: ../../../../deploy/qos/profiles.xml
  transport: shm
processes:
  trajectory_planner: {config: ../../../../config/trajectories/small_short.yaml}
  gpc_controller:     {config: controller.yaml}
  drive_allocator:    {config: controller.yaml}
  plant:              {component: plant_simulator, config: ../../../../config/plants/ideal.yaml}
