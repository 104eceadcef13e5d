#pragma once
// A deployment file (deploy/sim.yaml, deploy/hardware.yaml): which processes run, with which
// config files, the timing mode, Ts, the DDS domain and QoS. Paths in it are relative to the
// deployment file itself. The same file drives the offline loop, every component process and
// the launcher, so a run is described in exactly one place.

#include <string>
#include <utility>
#include <vector>

#include "config/timing_mode.hpp"
#include "robot/model_error.hpp"

namespace pgpc {

/// The process that owns the sample clock and the drives (processes.plant.component): the
/// simulator of the robot, or the bridge to its drives (or to the drive emulator).
enum class PlantComponent { kPlantSimulator, kHardwareBridge };

/// Supervision of a run (deploy file keys `following_error` and `limit_hit_share`), on by
/// default. The following-error window is CiA 402's (objects 6065h window, 6066h time-out), here
/// on the platform pose the controller estimates from the encoders, against the reference w(k):
/// a pose error outside the window for `time` faults the run (FollowingErrorMonitor).
struct SupervisionConfig {
  bool following_error = true;         ///< false: off, with a warning at start
  double position_window = 0.02;       ///< |p_est - p_ref| (x, y) [m]
  double orientation_window = 0.1;     ///< |phi_est - phi_ref| [rad] (3 DOF)
  double following_error_time = 0.05;  ///< outside the window this long faults [s]
  /// A run whose allocations were at the torque limits in more than this share of its samples
  /// fails (non-zero exit) even without a following-error fault; 1 switches the check off.
  double limit_hit_share = 0.05;
  /// Frozen-encoder check (deploy file `frozen_encoder`): a drive whose angle reads exactly the
  /// same for `frozen_encoder_time` while the model predicts it moved more than
  /// frozen_encoder_counts encoder steps faults the run, naming the drive.
  bool frozen_encoder = true;
  double frozen_encoder_time = 0.02;    ///< [s]
  double frozen_encoder_counts = 20.0;  ///< predicted motion that must show [encoder steps]
};

/// DDS Security (deploy file key `security`), on by default: each component authenticates with
/// its certificate and acts within its signed permissions, everything on the wire encrypted.
/// `dir` holds what deploy/security/make_security makes (the launcher runs it on first use).
struct SecurityConfig {
  bool enabled = true;  ///< false: off, with a warning at the start of every process
  std::string dir;      ///< resolved; required when enabled (checked by the DDS programs)
};

/// Realtime hygiene (deploy file key `realtime`; with `timing: realtime` only): the loop
/// processes (not the recorder) run at SCHED_FIFO `priority` where permitted, lock the pages they
/// touch (mlockall with MCL_ONFAULT: what the process uses, not every mapping it reserves), and
/// pin their threads to a CPU list: `cpus` for every loop process, or `processes.<name>.cpus`
/// for one (trajectory_planner, gpc_controller, drive_allocator, plant).
struct RealtimeConfig {
  int priority = 40;        ///< SCHED_FIFO priority 1..98; the default 40 is below IRQ threads' 50
  bool lock_memory = true;  ///< false: pages may be swapped out (a major fault stalls the loop)
  std::vector<int> cpus;    ///< every loop process's CPUs; empty: not pinned
  std::vector<std::pair<std::string, std::vector<int>>> process_cpus;  ///< per process entry
  /// The CPUs of a component (plant_simulator and hardware_bridge: `plant`).
  const std::vector<int>& loop_cpus(const std::string& component) const;
};

/// Lockstep scheduling (deploy file key `lockstep`; with `timing: lockstep` only): every process
/// of the run, the recorder included, at SCHED_FIFO `priority` where permitted; 0 (the default)
/// keeps normal scheduling. A lockstep sample is a chain of hand-offs between five processes,
/// and under normal scheduling each woken process waits for the CPU the one before it (or
/// anything else) still holds. The run then takes most of the machine while it lasts (the
/// kernel keeps 5 % for normal tasks), so it is a choice for a machine given to the runs.
/// The recorder too: lockstep's KEEP_ALL flow control waits for it, and a normal-priority
/// recorder behind SCHED_FIFO loop processes slowed the run to 1.7-3.5x real time.
struct LockstepConfig {
  int priority = 0;  ///< SCHED_FIFO priority 1..98; 0: normal scheduling
};

struct DeployConfig {
  std::string name;
  std::string source;
  double Ts = 0.01;  ///< sample period [s]
  TimingMode timing = TimingMode::kLockstep;
  double command_timeout = 0.05;  ///< realtime: no command for this long -> safe state [s]
  SupervisionConfig supervision;
  RealtimeConfig realtime;
  LockstepConfig lockstep;
  std::string robot;  ///< robot description file
  // DDS
  int domain_id = 0;
  std::string qos_profiles;       ///< Fast DDS XML profiles file
  std::string transport = "shm";  ///< shm (shared memory + UDP loopback) or udp (UDP only)
  SecurityConfig security;
  /// How participants find each other (dds.discovery): multicast (Fast DDS's simple discovery),
  /// server (a Fast DDS Discovery Server at discovery_server "IP:PORT", which the launcher
  /// starts unless discovery_server_external) or peers (simple discovery to static unicast
  /// locators, discovery_peers "IP" each, no multicast needed).
  std::string discovery = "multicast";
  std::string discovery_server;              ///< "IP:PORT" (server)
  bool discovery_server_external = false;    ///< server: one already runs there
  std::vector<std::string> discovery_peers;  ///< IPv4 addresses (peers)
  // Processes and their configs.
  std::string trajectory;  ///< trajectory_planner config
  std::string controller;  ///< gpc_controller config
  std::string allocator;   ///< drive_allocator config
  PlantComponent plant_component = PlantComponent::kPlantSimulator;
  std::string plant;  ///< plant config
  /// The simulated robot (plant_simulator, or the drive emulator standing in): its own robot
  /// file (processes.plant.robot; empty: `robot`) and model error (robot/model_error.hpp).
  /// Only the plant reads them: the controller never does.
  std::string plant_robot;
  ModelError model_error;
  /// Optional stand-in for the robot the launcher starts beside a hardware bridge (the drive
  /// emulator); empty for a real robot or the simulator.
  std::string stand_in_component;
  std::string stand_in_config;
};

/// Strict; throws ConfigError naming the file, key and reason. Paths come back resolved.
DeployConfig load_deploy_config(const std::string& file);

/// The robot the plant (or the drive emulator) simulates: processes.plant.robot (or `robot`)
/// with processes.plant.model_error applied. Throws ConfigError as the loaders do.
RobotDescription load_plant_robot(const DeployConfig& deploy);

const char* to_string(TimingMode mode);
/// "plant_simulator" | "hardware_bridge": the deploy file's words (and the process names).
const char* to_string(PlantComponent component);

}  // namespace pgpc
