// drive_emulator: stands in for the drive electronics of the robot. Serves the drive protocol
// (components/drive_protocol/README.md) on UDP and runs the plant model of pgpc_core (profile
// with_drives by default) one sample Ts per accepted target frame.
//
//   drive_emulator --deploy FILE [--config FILE] [--listen ADDR:PORT] [--out DIR]
//
// Exit codes: 0 clean stop (SIGINT/SIGTERM), 1 runtime fault (socket), 2 bad command line,
// 3 bad config.

#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <system_error>

#include "config/config_node.hpp"
#include "emulator_server.hpp"
#include "log.hpp"

namespace {

constexpr int kExitOk = 0, kExitFault = 1, kExitUsage = 2, kExitConfig = 3;

constexpr const char* kUsage =
    "usage: drive_emulator --deploy FILE [--config FILE] [--listen ADDR:PORT] [--out DIR]\n"
    "  Emulates the robot's drives behind the drive protocol (UDP), on the plant model.\n"
    "  --deploy FILE       deployment file (deploy/hardware.yaml): the robot and Ts; the\n"
    "                      initial pose is its trajectory's start\n"
    "  --config FILE       emulator settings (config/hardware/emulator.yaml): plant profile,\n"
    "                      watchdog, fault injection; default: built-in defaults and the\n"
    "                      nearest config/plants/with_drives.yaml above the deployment file\n"
    "  --listen ADDR:PORT  UDP endpoint to serve (default: the config's listen,\n"
    "                      127.0.0.1:47402)\n"
    "  --out DIR           write DIR/drive_emulator.json (frames, drops by reason, CRC\n"
    "                      errors, injections, watchdog trips) at the end\n"
    "  Stops cleanly on SIGINT or SIGTERM. Exit codes: 0 clean stop, 1 runtime fault,\n"
    "  2 bad command line, 3 bad config.\n";

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler writes it");

extern "C" void on_signal(int) { g_stop.store(true); }

void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocked ppoll returns EINTR and the loop sees g_stop
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  using pgpc::emulator::log_line;
  std::string deploy, config, listen, out_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return kExitOk;
    } else if (a == "--deploy" && i + 1 < argc) {
      deploy = argv[++i];
    } else if (a == "--config" && i + 1 < argc) {
      config = argv[++i];
    } else if (a == "--listen" && i + 1 < argc) {
      listen = argv[++i];
    } else if (a == "--out" && i + 1 < argc) {
      out_dir = argv[++i];
    } else {
      std::fprintf(stderr, "[drive_emulator] unknown or incomplete argument '%s'\n%s", a.c_str(),
                   kUsage);
      return kExitUsage;
    }
  }
  if (deploy.empty()) {
    std::fprintf(stderr, "[drive_emulator] --deploy is required\n%s", kUsage);
    return kExitUsage;
  }
  pgpc::drive_protocol::Endpoint endpoint;
  if (!listen.empty() && !pgpc::drive_protocol::parse_endpoint(listen, endpoint)) {
    std::fprintf(stderr, "[drive_emulator] --listen: expected ADDR:PORT (IPv4), got '%s'\n",
                 listen.c_str());
    return kExitUsage;
  }

  pgpc::emulator::EmulatorSetup setup;
  try {
    setup = pgpc::emulator::load_emulator_setup(deploy, config);
    if (listen.empty()) pgpc::drive_protocol::parse_endpoint(setup.config.listen, endpoint);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[drive_emulator] bad config: %s\n", e.what());
    return kExitConfig;
  }

  install_signal_handlers();
  try {
    pgpc::emulator::EmulatorServer server(setup, endpoint);
    const bool ok = server.run(g_stop);
    if (!out_dir.empty()) {
      std::filesystem::create_directories(out_dir);
      server.write_stats(out_dir + "/drive_emulator.json");
    }
    const auto& s = server.emulator().stats();
    log_line(
        "stopped: %llu datagrams, %llu target frames run, %llu dropped (%llu CRC), %llu watchdog "
        "trips",
        static_cast<unsigned long long>(s.datagrams),
        static_cast<unsigned long long>(s.target_frames),
        static_cast<unsigned long long>(s.dropped_total()),
        static_cast<unsigned long long>(s.count(pgpc::emulator::DropReason::kBadCrc)),
        static_cast<unsigned long long>(s.watchdog_trips));
    if (!ok) {
      std::fprintf(stderr, "[drive_emulator] runtime fault: %s\n", server.error().c_str());
      return kExitFault;
    }
  } catch (const pgpc::ConfigError& e) {
    std::fprintf(stderr, "[drive_emulator] bad config: %s\n", e.what());
    return kExitConfig;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "[drive_emulator] bad config: %s\n", e.what());
    return kExitConfig;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[drive_emulator] runtime fault: %s\n", e.what());
    return kExitFault;
  }
  return kExitOk;
}
