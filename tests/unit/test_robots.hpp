#pragma once
// Shared test fixtures: the shipped robot files, loaded once per test, and a deploy file of the
// small robot's test deployment.

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "robot/robot_config.hpp"
#include "robot/robot_model.hpp"

namespace pgpc::test {

inline std::string source_path(const std::string& relative) {
  return std::string(PGPC_SOURCE_DIR) + "/" + relative;
}

inline std::vector<std::string> shipped_robot_names() {
  return {"planar_4rrr", "planar_4rrr_small", "planar_3rrr", "planar_point_3rr"};
}

inline RobotModel load_shipped_robot(const std::string& name) {
  return RobotModel(load_robot_description(source_path("config/robots/" + name + ".yaml")));
}

/// A pose near home, inside the workspace of every shipped robot.
inline Eigen::VectorXd test_pose(const RobotModel& model, double a, double b, double c) {
  Eigen::VectorXd x(model.dof());
  x(0) = a;
  x(1) = b;
  if (model.dof() == 3) x(2) = c;
  return x;
}

/// Writes TempDir()/<name>.yaml: the small robot's short lockstep deployment, with `top_yaml`
/// (whole lines of top-level keys) before `processes` and `plant_extra` inside the plant's
/// entry (", key: value").
inline std::string write_small_deploy(const std::string& name, const std::string& top_yaml,
                                      const std::string& plant_extra = "") {
  const std::string file = ::testing::TempDir() + name + ".yaml";
  std::ofstream out(file);
  out << "name: " << name << "\nTs: 0.01\n"
      << "robot: " << source_path("config/robots/planar_4rrr_small.yaml") << "\n"
      << "dds: {domain_id: 0, qos_profiles: " << source_path("deploy/qos/profiles.xml") << "}\n"
      << top_yaml << "processes:\n"
      << "  trajectory_planner: {config: " << source_path("config/trajectories/small_short.yaml")
      << "}\n"
      << "  gpc_controller: {config: " << source_path("config/controllers/fig3a.yaml") << "}\n"
      << "  drive_allocator: {config: " << source_path("config/controllers/fig3a.yaml") << "}\n"
      << "  plant: {config: " << source_path("config/plants/ideal.yaml") << plant_extra << "}\n";
  return file;
}

}  // namespace pgpc::test
