#include "robot/robot_config.hpp"

#include <algorithm>
#include <cmath>

#include "config/config_node.hpp"
#include "robot/pose_check.hpp"
#include "robot/robot_model.hpp"

namespace pgpc {
namespace {

/// Function-local, so a robot loaded during another file's static initialisation works.
const std::vector<std::string>& arm_keys() {
  static const std::vector<std::string> keys = {"base",       "attachment",   "l1",
                                                "l2",         "m1",           "m2",
                                                "r1",         "r2",           "I1",
                                                "I2",         "elbow",        "rotor_inertia",
                                                "gear_ratio", "torque_limit", "encoder_counts"};
  return keys;
}

/// An arm entry overlays `arm_defaults`, so shared values are written once.
YAML::Node merged_arm(const YAML::Node& defaults, const YAML::Node& arm) {
  YAML::Node out(YAML::NodeType::Map);
  if (defaults.IsDefined() && defaults.IsMap()) {
    for (const auto& kv : defaults) out[kv.first.as<std::string>()] = kv.second;
  }
  for (const auto& kv : arm) out[kv.first.as<std::string>()] = kv.second;
  return out;
}

ArmDescription read_arm(const ConfigNode& a, PlatformKind kind) {
  ArmDescription arm;
  const Eigen::VectorXd base = a.vector("base", 2);
  arm.p_WA = base;
  arm.p_PC = kind == PlatformKind::kRigid
                 ? Eigen::Vector2d(a.vector("attachment", 2))
                 : Eigen::Vector2d(a.vector("attachment", 2, Eigen::Vector2d::Zero()));
  if (kind == PlatformKind::kPoint && arm.p_PC.norm() != 0.0) {
    a.fail("attachment",
           "a point platform has all attachments at the point; omit it or use [0, 0]");
  }
  arm.l1 = a.positive("l1");
  arm.l2 = a.positive("l2");
  arm.m1 = a.non_negative("m1", 0.0);
  arm.m2 = a.non_negative("m2", 0.0);
  arm.r1 = a.number("r1", 0.5 * arm.l1);
  arm.r2 = a.number("r2", 0.5 * arm.l2);
  if (!(arm.r1 >= 0.0 && arm.r1 <= arm.l1)) a.fail("r1", "must lie on the link, in [0, l1]");
  if (!(arm.r2 >= 0.0 && arm.r2 <= arm.l2)) a.fail("r2", "must lie on the link, in [0, l2]");
  arm.I1 = a.non_negative("I1", 0.0);
  arm.I2 = a.non_negative("I2", 0.0);
  arm.elbow = a.integer("elbow");
  if (arm.elbow != 1 && arm.elbow != -1) a.fail("elbow", "must be +1 or -1");
  arm.rotor_inertia = a.non_negative("rotor_inertia", 0.0);
  arm.gear_ratio = a.positive("gear_ratio", 1.0);
  arm.torque_limit = a.positive("torque_limit");
  arm.encoder_counts = a.integer("encoder_counts", 0);
  if (arm.encoder_counts < 0 || arm.encoder_counts > (1 << 30)) {
    a.fail("encoder_counts", "must be in [0, 2^30] (0: not known)");
  }
  a.finish();
  return arm;
}

}  // namespace

RobotDescription load_robot_description(const std::string& file) {
  const ConfigNode root = ConfigNode::load_file(file);
  RobotDescription d;
  d.source = file;
  d.name = root.text("name");

  const ConfigNode platform = root.child("platform");
  const std::string kind = platform.choice("kind", {"point", "rigid"}, "rigid");
  d.platform.kind = kind == "point" ? PlatformKind::kPoint : PlatformKind::kRigid;
  d.platform.mass = platform.positive("mass");
  d.platform.inertia = d.platform.kind == PlatformKind::kRigid
                           ? platform.positive("inertia")
                           : platform.non_negative("inertia", 0.0);
  platform.finish();

  const int n = d.dof();
  d.gravity = root.vector("gravity", 2, Eigen::Vector2d::Zero());
  const Eigen::VectorXd home = root.vector("home", n, Eigen::VectorXd::Zero(n));
  d.home.setZero();
  d.home.head(n) = home;
  d.characteristic_length = root.positive("characteristic_length", 0.1);
  if (root.has("margins")) {
    const ConfigNode margins = root.child("margins");
    d.leg_singularity_margin = margins.non_negative("leg_singularity", d.leg_singularity_margin);
    d.actuation_singularity_margin =
        margins.non_negative("actuation_singularity", d.actuation_singularity_margin);
    margins.finish();
  }

  YAML::Node defaults;
  if (root.has("arm_defaults")) {
    const ConfigNode def = root.child("arm_defaults");
    for (const auto& kv : def.raw()) {
      const std::string key = kv.first.as<std::string>();
      if (std::find(arm_keys().begin(), arm_keys().end(), key) == arm_keys().end()) {
        def.fail(key, "unknown key");
      }
    }
    defaults = def.raw();
  }
  const std::vector<ConfigNode> arms = root.children("arms");
  if (static_cast<int>(arms.size()) < n) {
    root.fail("arms", "need at least " + std::to_string(n) + " arms for " + std::to_string(n) +
                          " DOF, got " + std::to_string(arms.size()));
  }
  if (static_cast<int>(arms.size()) > kMaxArms) {
    root.fail("arms", "at most " + std::to_string(kMaxArms) + " arms are supported");
  }
  for (const ConfigNode& arm : arms) {
    const ConfigNode merged(merged_arm(defaults, arm.raw()), file, arm.path());
    d.arms.push_back(read_arm(merged, d.platform.kind));
  }
  root.finish();
  // `home` is where the robot rests and where its pose estimate starts: it must be a usable
  // pose of this robot, checked as every trajectory sample is.
  const RobotModel model(d);
  const PoseCheck home_check = check_pose(model, d.home.head(n));
  if (!home_check.ok) root.fail("home", home_check.reason);
  return d;
}

}  // namespace pgpc
