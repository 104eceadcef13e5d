#include "run/run_setup.hpp"

#include <utility>

#include "config/config_node.hpp"
#include "robot/robot_config.hpp"
#include "trajectory/trajectory_config.hpp"

namespace pgpc {

RunSetup make_run_setup(DeployConfig deploy) {
  RunSetup s;
  s.deploy = std::move(deploy);
  s.model = std::make_unique<RobotModel>(load_robot_description(s.deploy.robot));
  s.plant_model = std::make_unique<RobotModel>(load_plant_robot(s.deploy));
  if (s.plant_model->arm_count() != s.model->arm_count() ||
      s.plant_model->dof() != s.model->dof()) {
    throw ConfigError(s.deploy.source + ": processes.plant.robot: the simulated robot has " +
                      std::to_string(s.plant_model->arm_count()) + " drives and " +
                      std::to_string(s.plant_model->dof()) + " DOF, the controller's " +
                      std::to_string(s.model->arm_count()) + " and " +
                      std::to_string(s.model->dof()));
  }
  const TrajectoryConfig tc = load_trajectory_config(s.deploy.trajectory, s.model->dof());
  s.trajectory = std::make_unique<Trajectory>(Trajectory::plan(tc, *s.model, s.deploy.Ts));
  s.controller = load_controller_config(s.deploy.controller, *s.model);
  s.allocator = s.deploy.allocator == s.deploy.controller
                    ? s.controller
                    : load_controller_config(s.deploy.allocator, *s.model);
  if (s.allocator.gpc.design != s.controller.gpc.design) {
    throw ConfigError(s.deploy.source + ": processes: the allocator's config (" +
                      s.deploy.allocator + ") and the controller's (" + s.deploy.controller +
                      ") disagree on gpc.design");
  }
  // A hardware bridge's entry names the bridge's own file, not a plant profile: the plant is
  // the real robot (or the drive emulator), so the in-code default profile stands unused.
  if (s.deploy.plant_component == PlantComponent::kPlantSimulator) {
    s.plant = load_plant_config(s.deploy.plant);
  }
  return s;
}

RunSetup load_run_setup(const std::string& deploy_file) {
  return make_run_setup(load_deploy_config(deploy_file));
}

}  // namespace pgpc
