#include "bridge_config.hpp"

#include <stdexcept>

#include "config/config_node.hpp"
#include "drive_protocol/udp_socket.hpp"

namespace pgpc::loop {

BridgeConfig load_bridge_config(const std::string& file) {
  const ConfigNode root = ConfigNode::load_file(file);
  BridgeConfig c;
  c.source = file;
  c.drives = root.text("drives", c.drives);
  c.local = root.text("local", c.local);
  drive_protocol::Endpoint e;
  if (!drive_protocol::parse_endpoint(c.drives, e))
    root.fail("drives", "expected ADDR:PORT (IPv4)");
  if (!drive_protocol::parse_endpoint(c.local, e)) root.fail("local", "expected ADDR:PORT (IPv4)");
  c.link_timeout = root.positive("link_timeout", c.link_timeout);
  c.handshake_timeout = root.positive("handshake_timeout", c.handshake_timeout);
  c.max_consecutive_link_errors =
      root.integer("max_consecutive_link_errors", c.max_consecutive_link_errors);
  if (c.max_consecutive_link_errors < 0) root.fail("max_consecutive_link_errors", "must be >= 0");
  c.ratio_tolerance = root.positive("ratio_tolerance", c.ratio_tolerance);
  c.key_file = root.has("key_file") ? resolve_path(file, root.text("key_file"))
                                    : drive_protocol::find_deployment_key(file);
  if (c.key_file.empty()) {
    root.fail("key_file", std::string("not given, and no ") + drive_protocol::kDeploymentKeyPath +
                              " above this file (make one with deploy/drive_link_key)");
  }
  try {
    c.key = drive_protocol::load_link_key(c.key_file);
  } catch (const std::invalid_argument& bad) {
    root.fail("key_file", bad.what());
  }
  root.finish();
  return c;
}

}  // namespace pgpc::loop
