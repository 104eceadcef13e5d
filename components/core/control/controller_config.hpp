#pragma once
// YAML controller file -> ControllerSettings (section `gpc`) and AllocationSettings (section
// `allocation`). The GPC process reads the first, the drive allocator the second; both come
// from one file so that a tuning is one file. See config/controllers/*.yaml.

#include <string>

#include "control/drive_allocation.hpp"
#include "control/path_controller.hpp"

namespace pgpc {

struct ControllerConfig {
  std::string name;
  std::string source;
  ControllerSettings gpc;
  AllocationSettings allocation;
};

/// Strict: unknown keys, wrong types and out-of-range values throw ConfigError naming the key.
ControllerConfig load_controller_config(const std::string& file, const RobotModel& model);

const char* to_string(Design design);
const char* to_string(Solver solver);
const char* to_string(Criterion criterion);

}  // namespace pgpc
