#pragma once
// YAML robot description -> validated RobotDescription (see config/robots/*.yaml for the format).

#include <string>

#include "robot/robot_description.hpp"

namespace pgpc {

/// Reads and validates a robot file; throws ConfigError naming the file, key and reason.
RobotDescription load_robot_description(const std::string& file);

}  // namespace pgpc
