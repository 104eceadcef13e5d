#include "run/run_info.hpp"

#include "run/run_setup.hpp"

namespace pgpc {

RunInfo run_info(const RunSetup& s) {
  RunInfo info;
  info.robot = s.model->description().name;
  info.trajectory = s.trajectory->name();
  info.controller = s.controller.name;
  // Behind a hardware bridge the plant is the robot's drives (or their stand-in), no profile.
  if (s.deploy.plant_component == PlantComponent::kHardwareBridge) {
    info.plant = to_string(s.deploy.plant_component);
    if (!s.deploy.stand_in_component.empty()) info.plant += "+" + s.deploy.stand_in_component;
  } else {
    info.plant = to_string(s.plant.profile);
  }
  if (s.deploy.model_error.any() || !s.deploy.plant_robot.empty()) {
    info.plant += " on " + s.plant_model->description().name;
  }
  info.solver = to_string(s.controller.gpc.law.solver);
  info.criterion = to_string(s.controller.gpc.criterion);
  info.observer = s.controller.gpc.observer.enabled;
  info.design = to_string(s.controller.gpc.design);
  info.timing = to_string(s.deploy.timing);
  info.horizon = s.controller.gpc.law.horizon;
  info.lambda = s.controller.gpc.law.lambda;
  info.smoothing = s.controller.gpc.law.smoothing;
  info.Ts = s.deploy.Ts;
  info.antibacklash = s.allocator.allocation.antibacklash;
  return info;
}

}  // namespace pgpc
