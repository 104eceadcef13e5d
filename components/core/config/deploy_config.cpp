#include "config/deploy_config.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "config/config_node.hpp"
#include "config/xml_check.hpp"
#include "robot/robot_config.hpp"

namespace pgpc {

RobotDescription load_plant_robot(const DeployConfig& deploy) {
  const std::string& file = deploy.plant_robot.empty() ? deploy.robot : deploy.plant_robot;
  return apply_model_error(load_robot_description(file), deploy.model_error,
                           deploy.source + ": processes.plant.model_error");
}

const char* to_string(TimingMode mode) {
  return mode == TimingMode::kLockstep ? "lockstep" : "realtime";
}

const char* to_string(PlantComponent component) {
  return component == PlantComponent::kPlantSimulator ? "plant_simulator" : "hardware_bridge";
}

namespace {
std::string existing_file(const ConfigNode& node, const std::string& key) {
  const std::string path = resolve_path(node.file(), node.text(key));
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    node.fail(key, path + " is a directory, expected a file");
  if (!std::filesystem::is_regular_file(path, ec)) node.fail(key, "no such file: " + path);
  return path;
}
/// A CPU list: distinct CPU numbers in [0, 1023] (CPU_SETSIZE), at least one.
std::vector<int> cpu_list(const ConfigNode& node, const std::string& key) {
  if (!node.raw()[key].IsSequence()) node.fail(key, "expected a list of CPU numbers, e.g. [1]");
  std::vector<int> cpus;
  for (const std::string& text : node.texts(key)) {
    std::size_t used = 0;
    int cpu = -1;
    try {
      cpu = std::stoi(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || cpu < 0 || cpu > 1023) {
      node.fail(key, "'" + text + "' is not a CPU number in [0, 1023]");
    }
    if (std::find(cpus.begin(), cpus.end(), cpu) != cpus.end()) {
      node.fail(key, "CPU " + text + " is listed twice");
    }
    cpus.push_back(cpu);
  }
  if (cpus.empty()) node.fail(key, "an empty CPU list; leave the key out to not pin");
  return cpus;
}
}  // namespace

const std::vector<int>& RealtimeConfig::loop_cpus(const std::string& component) const {
  const std::string entry =
      component == "plant_simulator" || component == "hardware_bridge" ? "plant" : component;
  for (const auto& [name, list] : process_cpus) {
    if (name == entry) return list;
  }
  return cpus;
}

DeployConfig load_deploy_config(const std::string& file) {
  const ConfigNode root = ConfigNode::load_file(file);
  DeployConfig d;
  d.source = file;
  d.name = root.text("name");
  d.Ts = root.positive("Ts");
  if (d.Ts < 1e-4 || d.Ts > 1.0) root.fail("Ts", "must be in [1e-4, 1] s");
  d.timing = root.choice("timing", {"lockstep", "realtime"}, "lockstep") == "lockstep"
                 ? TimingMode::kLockstep
                 : TimingMode::kRealtime;
  d.command_timeout = root.positive("command_timeout", 5.0 * d.Ts);
  if (d.command_timeout < d.Ts) root.fail("command_timeout", "must be at least one sample Ts");
  d.robot = existing_file(root, "robot");
  if (root.has("following_error")) {
    const ConfigNode f = root.child("following_error");
    SupervisionConfig& s = d.supervision;
    s.following_error = f.boolean("enabled", s.following_error);
    s.position_window = f.positive("position", s.position_window);
    s.orientation_window = f.positive("orientation", s.orientation_window);
    s.following_error_time = f.non_negative("time", s.following_error_time);
    if (s.following_error_time > 10.0) f.fail("time", "must be at most 10 s");
    f.finish();
  }
  if (root.has("frozen_encoder")) {
    const ConfigNode f = root.child("frozen_encoder");
    SupervisionConfig& s = d.supervision;
    s.frozen_encoder = f.boolean("enabled", s.frozen_encoder);
    s.frozen_encoder_time = f.positive("time", s.frozen_encoder_time);
    if (s.frozen_encoder_time > 10.0) f.fail("time", "must be at most 10 s");
    s.frozen_encoder_counts = f.positive("counts", s.frozen_encoder_counts);
    f.finish();
  }
  d.supervision.limit_hit_share =
      root.non_negative("limit_hit_share", d.supervision.limit_hit_share);
  if (d.supervision.limit_hit_share > 1.0) root.fail("limit_hit_share", "must be in [0, 1]");

  if (root.has("realtime")) {
    const ConfigNode r = root.child("realtime");
    RealtimeConfig& rt = d.realtime;
    rt.priority = r.integer("priority", rt.priority);
    if (rt.priority < 0 || rt.priority > 98) {
      r.fail("priority", "must be in [1, 98] (SCHED_FIFO), or 0 for normal scheduling");
    }
    rt.lock_memory = r.boolean("lock_memory", rt.lock_memory);
    if (r.has("cpus")) rt.cpus = cpu_list(r, "cpus");
    r.finish();
  }

  if (root.has("lockstep")) {
    const ConfigNode l = root.child("lockstep");
    d.lockstep.priority = l.integer("priority", d.lockstep.priority);
    if (d.lockstep.priority < 0 || d.lockstep.priority > 98) {
      l.fail("priority", "must be in [1, 98] (SCHED_FIFO), or 0 for normal scheduling");
    }
    if (d.lockstep.priority > 0 && d.timing != TimingMode::kLockstep) {
      l.fail("priority", "applies to timing: lockstep only (realtime has realtime.priority)");
    }
    l.finish();
  }

  const ConfigNode dds = root.child("dds");
  d.domain_id = dds.integer("domain_id");
  if (d.domain_id < 0 || d.domain_id > 232) dds.fail("domain_id", "must be in [0, 232]");
  d.qos_profiles = existing_file(dds, "qos_profiles");
  try {
    check_xml_file(d.qos_profiles);
  } catch (const ConfigError& e) {
    dds.fail("qos_profiles", e.what());
  }
  d.transport = dds.choice("transport", {"shm", "udp"}, "shm");
  if (dds.has("discovery")) {
    const ConfigNode disc = dds.child("discovery");
    d.discovery = disc.choice("mode", {"multicast", "server", "peers"}, "multicast");
    const auto ipv4 = [&](const std::string& key, const std::string& text) {
      in_addr parsed{};
      if (::inet_pton(AF_INET, text.c_str(), &parsed) != 1) {
        disc.fail(key, "\"" + text + "\" is not an IPv4 address");
      }
    };
    if (d.discovery == "server") {
      d.discovery_server = disc.text("server");
      const auto colon = d.discovery_server.rfind(':');
      if (colon == std::string::npos)
        disc.fail("server", "expected IP:PORT, got \"" + d.discovery_server + "\"");
      ipv4("server", d.discovery_server.substr(0, colon));
      const std::string port = d.discovery_server.substr(colon + 1);
      if (port.empty() || port.size() > 5 ||
          port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) < 1 ||
          std::stoi(port) > 65535) {
        disc.fail("server", "the port must be 1..65535, got \"" + port + "\"");
      }
      d.discovery_server_external = disc.boolean("external", false);
    } else if (d.discovery == "peers") {
      if (!disc.has("peers")) disc.fail("peers", "missing: a list of 1 to 64 IPv4 addresses");
      d.discovery_peers = disc.texts("peers");
      if (d.discovery_peers.empty() || d.discovery_peers.size() > 64) {
        disc.fail("peers", "expected a list of 1 to 64 IPv4 addresses");
      }
      for (const std::string& peer : d.discovery_peers) ipv4("peers", peer);
    }
    disc.finish();
    if (d.discovery != "multicast" && d.transport != "udp") {
      dds.fail("discovery",
               "server and peers are for deployments across hosts: they need "
               "transport: udp");
    }
  }
  dds.finish();

  if (root.has("security")) {
    const ConfigNode s = root.child("security");
    d.security.enabled = s.boolean("enabled", true);
    // Absolute: Fast DDS takes the files as file:// URIs.
    if (s.has("dir")) {
      d.security.dir = std::filesystem::absolute(resolve_path(s.file(), s.text("dir")))
                           .lexically_normal()
                           .string();
    }
    s.finish();
  }
  if (d.discovery == "server" && d.security.enabled) {
    root.fail("dds.discovery.mode",
              "server needs security: {enabled: false}: Fast DDS 2.9 has no "
              "secure discovery server (it came in 2.10); a secure deployment across hosts uses "
              "mode: peers");
  }

  const ConfigNode processes = root.child("processes");
  const auto config_of = [&](const std::string& name) {
    const ConfigNode p = processes.child(name);
    const std::string path = existing_file(p, "config");
    if (p.has("cpus")) d.realtime.process_cpus.emplace_back(name, cpu_list(p, "cpus"));
    return std::make_pair(p, path);
  };
  {
    auto [p, path] = config_of("trajectory_planner");
    d.trajectory = path;
    p.finish();
  }
  {
    auto [p, path] = config_of("gpc_controller");
    d.controller = path;
    p.finish();
  }
  {
    auto [p, path] = config_of("drive_allocator");
    d.allocator = path;
    p.finish();
  }
  {
    auto [p, path] = config_of("plant");
    d.plant = path;
    const PlantComponent simulator = PlantComponent::kPlantSimulator;
    const PlantComponent bridge = PlantComponent::kHardwareBridge;
    d.plant_component = p.choice("component", {to_string(simulator), to_string(bridge)},
                                 to_string(simulator)) == to_string(bridge)
                            ? bridge
                            : simulator;
    const bool simulated = d.plant_component == simulator || p.has("stand_in");
    for (const char* key : {"robot", "model_error"}) {
      if (p.has(key) && !simulated) {
        p.fail(key,
               "only a simulated robot (plant_simulator, or a hardware_bridge's stand_in) "
               "can differ from the robot file");
      }
    }
    if (p.has("robot")) d.plant_robot = existing_file(p, "robot");
    if (p.has("model_error")) {
      const ConfigNode e = p.child("model_error");
      ModelError& me = d.model_error;
      if (e.has("link_mass_scale")) {
        const bool list = e.raw()["link_mass_scale"].IsSequence();
        const Eigen::VectorXd s = list ? e.vector("link_mass_scale", -1)
                                       : Eigen::VectorXd::Constant(1, e.number("link_mass_scale"));
        if (s.size() < 1 || s.size() > kMaxArms)
          e.fail("link_mass_scale", "expected 1 to 8 numbers");
        for (Eigen::Index i = 0; i < s.size(); ++i) {
          if (!(s(i) > 0.0 && s(i) <= 100.0)) e.fail("link_mass_scale", "each must be in (0, 100]");
          me.link_mass_scale.push_back(s(i));
        }
      }
      me.platform_mass_scale = e.positive("platform_mass_scale", 1.0);
      if (me.platform_mass_scale > 100.0) e.fail("platform_mass_scale", "must be in (0, 100]");
      if (e.has("payload")) {
        const ConfigNode pl = e.child("payload");
        me.payload_mass = pl.non_negative("mass", 0.0);
        me.payload_inertia = pl.non_negative("inertia", 0.0);
        if (me.payload_mass > 1e3) pl.fail("mass", "must be at most 1000 kg");
        if (me.payload_inertia > 1e3) pl.fail("inertia", "must be at most 1000 kg m^2");
        pl.finish();
      }
      e.finish();
    }
    if (p.has("stand_in")) {
      if (d.plant_component != bridge) {
        p.fail("stand_in", "only a hardware_bridge has a stand-in for the robot");
      }
      const ConfigNode s = p.child("stand_in");
      d.stand_in_component = s.choice("component", {"drive_emulator"}, "drive_emulator");
      d.stand_in_config = existing_file(s, "config");
      s.finish();
    }
    p.finish();
  }
  processes.finish();
  root.finish();
  return d;
}

}  // namespace pgpc
