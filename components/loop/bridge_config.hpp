#pragma once
// The hardware bridge's settings (config/hardware/bridge.yaml; strict: unknown keys are
// errors, every message "file: key: reason").

#include <string>

#include "drive_protocol/session.hpp"

namespace pgpc::loop {

struct BridgeConfig {
  std::string source = "<built-in bridge defaults>";
  std::string drives = "127.0.0.1:47402";  ///< the drive controller's UDP endpoint
  std::string local = "0.0.0.0:0";         ///< the bridge's own endpoint (port 0: any)
  double link_timeout = 0.05;              ///< [s] no valid actual frame -> FAULT
  double handshake_timeout = 2.0;          ///< [s] identity reply, enabling
  int max_consecutive_link_errors = 10;    ///< invalid datagrams in a row -> FAULT; 0 off
  double ratio_tolerance = 1e-9;           ///< relative, gear ratio / torque limit / Ts
  /// The drive link's pre-shared key file (relative to the config file; default: the nearest
  /// deploy/keys/drive_link.key above it), made by deploy/drive_link_key, mode 0600.
  std::string key_file;
  drive_protocol::LinkKey key{};  ///< its contents
};

/// Reads and validates a bridge file; throws ConfigError naming the file, key and reason.
BridgeConfig load_bridge_config(const std::string& file);

}  // namespace pgpc::loop
