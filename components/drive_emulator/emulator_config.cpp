#include "emulator_config.hpp"

#include <filesystem>
#include <stdexcept>

#include "config/config_node.hpp"
#include "drive_protocol/frames.hpp"
#include "drive_protocol/udp_socket.hpp"
#include "robot/robot_config.hpp"
#include "trajectory/trajectory_config.hpp"

namespace pgpc::emulator {
namespace {

using drive_protocol::FaultCode;

constexpr FaultCode kInjectableCodes[] = {FaultCode::kInjected,       FaultCode::kEncoder,
                                          FaultCode::kFollowingError, FaultCode::kOverTorqueRequest,
                                          FaultCode::kInternal,       FaultCode::kLinkErrors,
                                          FaultCode::kWatchdogTimeout};

double percent(const ConfigNode& node, const std::string& key) {
  const double v = node.non_negative(key, 0.0);
  if (v > 100.0) node.fail(key, "must be in [0, 100] %, got " + std::to_string(v));
  return v;
}

/// Entries of a sequence key that may be absent; `key:` with no value is an error, not a
/// silently ignored line.
std::vector<ConfigNode> optional_list(const ConfigNode& node, const std::string& key) {
  if (node.raw().IsMap() && node.raw()[key].IsDefined() && node.raw()[key].IsNull()) {
    node.fail(key, "expected a sequence (write [] for none)");
  }
  if (!node.has(key)) return {};
  return node.children(key);
}

TimedInjection timed(const ConfigNode& entry, TimedInjection::Kind kind) {
  TimedInjection t;
  t.kind = kind;
  t.where = entry.file() + ": " + entry.path();
  t.drive = entry.integer("drive");
  if (t.drive < 0) entry.fail("drive", "must be >= 0, got " + std::to_string(t.drive));
  t.at = entry.number("at");
  if (t.at < 0.0) entry.fail("at", "must be >= 0 s, got " + std::to_string(t.at));
  if (kind == TimedInjection::Kind::kRaiseFault) {
    std::vector<std::string> names;
    for (FaultCode c : kInjectableCodes) names.emplace_back(drive_protocol::to_string(c));
    const std::string name = entry.choice("code", names, "injected");
    for (FaultCode c : kInjectableCodes) {
      if (name == drive_protocol::to_string(c)) t.code = c;
    }
  }
  entry.finish();
  return t;
}

/// The nearest <dir>/config/plants/with_drives.yaml in the deployment file's directory or
/// above it (deploy/ and deploy/paper/ both find the repository's config/).
std::string default_plant_file(const std::string& deploy_file) {
  namespace fs = std::filesystem;
  fs::path dir = fs::absolute(fs::path(deploy_file)).parent_path();
  for (;;) {
    const fs::path candidate = dir / "config" / "plants" / "with_drives.yaml";
    if (fs::is_regular_file(candidate)) return candidate.lexically_normal().string();
    if (dir == dir.parent_path() || dir.empty()) break;
    dir = dir.parent_path();
  }
  throw ConfigError(deploy_file +
                    ": no config/plants/with_drives.yaml in its directory or above it; give "
                    "the plant profile with --config FILE (key plant)");
}

}  // namespace

EmulatorConfig load_emulator_config(const std::string& file) {
  const ConfigNode root = ConfigNode::load_file(file);
  EmulatorConfig c;
  c.source = file;
  if (root.has("plant")) {
    c.plant = resolve_path(file, root.text("plant"));
    if (!std::filesystem::is_regular_file(c.plant)) root.fail("plant", "no such file: " + c.plant);
  } else {
    (void)root.text("plant", "");
  }
  c.listen = root.text("listen", c.listen);
  drive_protocol::Endpoint endpoint;
  if (!drive_protocol::parse_endpoint(c.listen, endpoint)) {
    root.fail("listen", "expected ADDR:PORT (IPv4, e.g. 127.0.0.1:47402), got '" + c.listen + "'");
  }
  if (root.has("initial_pose")) c.initial_pose = root.vector("initial_pose", -1);
  c.watchdog_timeout = root.positive("watchdog_timeout", c.watchdog_timeout);
  if (c.watchdog_timeout < 1e-3 || c.watchdog_timeout > 10.0) {
    root.fail("watchdog_timeout",
              "must be in [0.001, 10] s, got " + std::to_string(c.watchdog_timeout));
  }
  c.link_error_limit = root.integer("link_error_limit", c.link_error_limit);
  if (c.link_error_limit < 0) {
    root.fail("link_error_limit",
              "must be >= 0 (0: off), got " + std::to_string(c.link_error_limit));
  }
  c.over_torque_ratio = root.positive("over_torque_ratio", c.over_torque_ratio);
  if (c.over_torque_ratio < 1.0) {
    root.fail("over_torque_ratio", "must be >= 1, got " + std::to_string(c.over_torque_ratio));
  }
  c.control_messages = root.boolean("control_messages", c.control_messages);
  if (root.has("key_file")) {
    c.key_file = resolve_path(file, root.text("key_file"));
    try {
      (void)drive_protocol::load_link_key(c.key_file);  // named here, with the key
    } catch (const std::invalid_argument& e) {
      root.fail("key_file", e.what());
    }
  }

  if (root.has("fault_injection")) {
    const ConfigNode fi = root.child("fault_injection");
    FaultInjection& f = c.injection;
    const int seed = fi.integer("seed", 1);
    if (seed < 0) fi.fail("seed", "must be >= 0, got " + std::to_string(seed));
    f.seed = static_cast<std::uint64_t>(seed);
    f.drop_percent = percent(fi, "drop_percent");
    f.drop_reply_percent = percent(fi, "drop_reply_percent");
    f.corrupt_crc_percent = percent(fi, "corrupt_crc_percent");
    f.delay_ms = fi.non_negative("delay_ms", 0.0);
    if (f.delay_ms > kMaxDelayMs) {
      fi.fail("delay_ms", "must be in [0, 1000] ms, got " + std::to_string(f.delay_ms));
    }
    for (const ConfigNode& e : optional_list(fi, "freeze_encoder")) {
      f.timed.push_back(timed(e, TimedInjection::Kind::kFreezeEncoder));
    }
    for (const ConfigNode& e : optional_list(fi, "raise_fault")) {
      f.timed.push_back(timed(e, TimedInjection::Kind::kRaiseFault));
    }
    if (static_cast<int>(f.timed.size()) > kMaxTimedInjections) {
      fi.fail("", "at most " + std::to_string(kMaxTimedInjections) +
                      " freeze_encoder and raise_fault entries in all");
    }
    fi.finish();
  }
  root.finish();
  return c;
}

EmulatorSetup load_emulator_setup(const std::string& deploy_file, const std::string& config_file) {
  EmulatorSetup s;
  s.deploy = load_deploy_config(deploy_file);
  if (!config_file.empty()) s.config = load_emulator_config(config_file);
  // The drives move the simulated robot: the deploy file's, or the plant entry's own robot and
  // model error (a stand-in may differ from the controller's model; the bridge checks only the
  // drives' identity against the robot file: count, gear ratios, torque limits).
  s.model = std::make_unique<RobotModel>(load_plant_robot(s.deploy));
  const int m = s.model->arm_count();
  if (m > drive_protocol::kMaxDrives) {
    throw ConfigError(s.deploy.robot + ": arms: the drive link carries at most " +
                      std::to_string(drive_protocol::kMaxDrives) + " drives, got " +
                      std::to_string(m));
  }
  const std::string plant_file =
      s.config.plant.empty() ? default_plant_file(deploy_file) : s.config.plant;
  s.config.plant = plant_file;
  s.plant = load_plant_config(plant_file);
  if (s.config.key_file.empty()) {
    s.config.key_file =
        drive_protocol::find_deployment_key(config_file.empty() ? deploy_file : config_file);
    if (s.config.key_file.empty()) {
      throw ConfigError((config_file.empty() ? deploy_file : config_file) +
                        ": key_file: not given, and no " + drive_protocol::kDeploymentKeyPath +
                        " above this file (make one with deploy/drive_link_key)");
    }
  }
  try {
    s.key = drive_protocol::load_link_key(s.config.key_file);
  } catch (const std::invalid_argument& e) {
    throw ConfigError((config_file.empty() ? deploy_file : config_file) +
                      ": key_file: " + e.what());
  }

  if (s.config.initial_pose) {
    if (s.config.initial_pose->size() != s.model->dof()) {
      throw ConfigError(s.config.source + ": initial_pose: expected " +
                        std::to_string(s.model->dof()) + " numbers for " +
                        s.model->description().name + ", got " +
                        std::to_string(s.config.initial_pose->size()));
    }
    s.initial_pose = *s.config.initial_pose;
  } else {
    s.initial_pose = load_trajectory_config(s.deploy.trajectory, s.model->dof()).start;
  }
  for (const TimedInjection& t : s.config.injection.timed) {
    if (t.drive >= m) {
      throw ConfigError(t.where + ".drive: must be in [0, " + std::to_string(m - 1) + "] for " +
                        s.model->description().name + ", got " + std::to_string(t.drive));
    }
  }
  return s;
}

}  // namespace pgpc::emulator
