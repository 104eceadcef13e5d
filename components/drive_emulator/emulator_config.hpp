#pragma once
// The drive emulator's settings (config/hardware/emulator.yaml, strict: unknown keys are
// errors) and everything it needs to run, loaded before the socket opens: the robot and Ts of
// the deployment file, the plant profile (with_drives by default), the initial pose.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "config/deploy_config.hpp"
#include "drive_protocol/fault_codes.hpp"
#include "drive_protocol/session.hpp"
#include "robot/robot_model.hpp"
#include "sim/plant_config.hpp"

namespace pgpc::emulator {

/// At most this many timed injections (config plus control messages) may be pending.
inline constexpr int kMaxTimedInjections = 16;
/// Upper bound of the reply delay [ms].
inline constexpr double kMaxDelayMs = 1000.0;

/// An injection at drive time `at` [s] (sample count x Ts, not wall clock: runs repeat).
struct TimedInjection {
  enum class Kind : std::uint8_t { kRaiseFault, kFreezeEncoder };
  Kind kind = Kind::kRaiseFault;
  int drive = 0;
  double at = 0.0;
  drive_protocol::FaultCode code = drive_protocol::FaultCode::kInjected;  ///< kRaiseFault only
  std::string where;  ///< "file: key" for messages
};

struct FaultInjection {
  std::uint64_t seed = 1;            ///< of the std::mt19937_64 generators the rolls draw from
  double drop_percent = 0.0;         ///< target frames lost before the drives see them [%]
  double drop_reply_percent = 0.0;   ///< actual frames lost after the drives ran [%]
  double delay_ms = 0.0;             ///< every actual frame sent this late [ms]
  double corrupt_crc_percent = 0.0;  ///< actual frames sent with a wrong CRC [%]
  std::vector<TimedInjection> timed;
};

struct EmulatorConfig {
  std::string source = "<built-in emulator defaults>";
  /// Plant profile file; empty: the nearest config/plants/with_drives.yaml above the
  /// deployment file.
  std::string plant;
  std::string listen = "127.0.0.1:47402";  ///< ADDR:PORT (the --listen option overrides it)
  /// Pose the robot rests at when the emulator starts; default: the deployment's trajectory
  /// start (where plant_simulator starts too).
  std::optional<Eigen::VectorXd> initial_pose;
  double watchdog_timeout = 0.05;  ///< [s] no valid target frame while enabled -> quick stop
  /// This many consecutive invalid datagrams while enabled -> fault link_errors; 0 = off.
  int link_error_limit = 10;
  /// |target torque| above ratio x torque limit -> fault over_torque_request (between 1 and
  /// the ratio the torque is clamped to the limit).
  double over_torque_ratio = 1.5;
  /// Accept control (fault injection) messages at run time, sealed with the control key
  /// (derived from the pre-shared key). Off by default.
  bool control_messages = false;
  /// The drive link's pre-shared key file (relative to this file; default: the nearest
  /// deploy/keys/drive_link.key above it, or above the deployment file without a config).
  std::string key_file;
  FaultInjection injection;
};

/// Reads and validates an emulator file; throws ConfigError "file: key: reason".
EmulatorConfig load_emulator_config(const std::string& file);

struct EmulatorSetup {
  DeployConfig deploy;
  drive_protocol::LinkKey key{};  ///< config.key_file's contents
  std::unique_ptr<RobotModel> model;
  PlantConfig plant;
  Eigen::VectorXd initial_pose;
  EmulatorConfig config;
};

/// The deployment file gives the robot and Ts (its plant entry is not read: with the hardware
/// bridge it configures the bridge); config_file (may be empty: built-in defaults) the rest.
/// Throws ConfigError naming the file, key and reason, std::invalid_argument from a model
/// invariant.
EmulatorSetup load_emulator_setup(const std::string& deploy_file, const std::string& config_file);

}  // namespace pgpc::emulator
