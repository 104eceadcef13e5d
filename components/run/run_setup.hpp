#pragma once
// Everything one run needs, built and validated from a parsed deployment file before anything
// moves: the robot, the planned (and checked) trajectory, the controller and allocator
// tunings and the plant. The offline loop uses all of it; each DDS component its own part.
// A process parses its deploy file once (node::run does) and builds the set-up from that.

#include <memory>
#include <string>

#include "config/deploy_config.hpp"
#include "control/controller_config.hpp"
#include "robot/robot_model.hpp"
#include "sim/plant_config.hpp"
#include "trajectory/trajectory.hpp"

namespace pgpc {

struct RunSetup {
  DeployConfig deploy;
  std::unique_ptr<RobotModel> model;  ///< stable address: the components keep a pointer
  /// The robot the plant simulates (deploy.plant_robot with deploy.model_error); the same as
  /// `model` unless the deploy file says otherwise. Only the plant uses it.
  std::unique_ptr<RobotModel> plant_model;
  std::unique_ptr<Trajectory> trajectory;
  ControllerConfig controller;  ///< its gpc section drives the controller
  ControllerConfig allocator;   ///< its allocation section drives the allocator
  PlantConfig plant;
};

/// From an already parsed deployment (the files it names are read here). Throws ConfigError
/// (or std::invalid_argument from a model invariant) with a message naming the file and the
/// key; nothing is half-built on failure.
RunSetup make_run_setup(DeployConfig deploy);

/// load_deploy_config(deploy_file), then make_run_setup: for programs without a node (the
/// offline loop, the tests).
RunSetup load_run_setup(const std::string& deploy_file);

}  // namespace pgpc
