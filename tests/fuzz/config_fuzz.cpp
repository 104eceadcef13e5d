// libFuzzer harness of the YAML config loaders (issue 13): any bytes, read as a robot, trajectory,
// controller, plant or deploy file, are refused with an exception or accepted; never a crash, a
// hang, an unbounded allocation or undefined behaviour (ASan, UBSan). The first byte picks the
// loader; the rest is the file. An accepted trajectory is also planned on the small robot (the
// checks every sample gets), with the loaders' own bounds keeping that finite.
//
//   deploy/run fuzz [SECONDS]      (build-fuzz/config_fuzz, seeds tests/fuzz/corpus/config/)

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "config/deploy_config.hpp"
#include "control/controller_config.hpp"
#include "robot/robot_config.hpp"
#include "robot/robot_model.hpp"
#include "sim/plant_config.hpp"
#include "trajectory/trajectory.hpp"
#include "trajectory/trajectory_config.hpp"

namespace {

const pgpc::RobotModel& robot() {
  static const pgpc::RobotModel model(
      pgpc::load_robot_description(PGPC_ROOT_DIR "/config/robots/planar_4rrr_small.yaml"));
  return model;
}

/// The input as a file (the loaders take paths), one per process.
std::string write_input(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/pgpc_config_fuzz_" + std::to_string(::getpid()) + ".yaml";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t kind = data[0] % 5;
  const std::string file = write_input(data + 1, size - 1);
  try {
    switch (kind) {
      case 0: {
        const pgpc::RobotModel model(pgpc::load_robot_description(file));
        (void)model.dof();
        break;
      }
      case 1: {
        const pgpc::TrajectoryConfig config = pgpc::load_trajectory_config(file, robot().dof());
        const pgpc::Trajectory t = pgpc::Trajectory::plan(config, robot(), 0.01);
        (void)t.sample_count();
        break;
      }
      case 2:
        (void)pgpc::load_controller_config(file, robot());
        break;
      case 3:
        (void)pgpc::load_plant_config(file);
        break;
      default:
        (void)pgpc::load_deploy_config(file);
        break;
    }
  } catch (const std::exception&) {
    // Refused: what bad input must get.
  }
  return 0;
}
