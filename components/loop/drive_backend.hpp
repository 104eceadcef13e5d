#pragma once
// What the sample-clock owner drives, one sample at a time (ros2_control's hardware interface
// idea): the simulated plant (SimulatedDrives) or the robot's drives over the drive protocol
// (ProtocolDrives). SampleClockLoop calls measure() at t_k and step() once command k is in (or
// its wait is over); both are noexcept and allocate nothing.
//
// Units: angles [rad], velocities [rad/s], torques [N m], all at the joint; times [ns] on the
// loop's Clock.

#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace pgpc::loop {

/// DriveState k as the backend sees it (vectors sized at configure: m, m, 3 or 0).
struct DriveReading {
  Eigen::VectorXd q1;         ///< drive angles [rad]
  Eigen::VectorXd dq1;        ///< drive velocities [rad/s]
  Eigen::VectorXd true_pose;  ///< [m, m, rad]; empty where nobody knows it (hardware)
  bool valid = true;          ///< false: not fresh (a lost answer, a lost link, a stopped drive)
};

/// How sample k is driven.
enum class DriveMode : std::uint8_t {
  kTorque,  ///< the command's torques
  kSafe,    ///< the safe state: zero torque (simulation), quick stop on every drive (hardware)
};

enum class BackendStatus : std::uint8_t {
  kOk,
  kStop,  ///< the backend ends the run (a drive reported a fault): FAULT already published
};

/// Where a backend reports a run-time fault (FAULT on pgpc/status in the processes).
class FaultSink {
 public:
  virtual ~FaultSink() = default;
  virtual void fault(const char* reason) = 0;
};

class DriveBackend {
 public:
  virtual ~DriveBackend() = default;
  /// Realtime, once: sample 0 is due at t0_ns.
  virtual void start(std::int64_t t0_ns) noexcept { (void)t0_ns; }
  /// Realtime: the loop itself lost real time and re-anchored its schedule at now_ns; a
  /// backend with timers of its own gives them a fresh window too.
  virtual void on_overrun(std::int64_t now_ns) noexcept { (void)now_ns; }
  /// State k into `out`, at t_k (now_ns: the wake).
  virtual void measure(std::uint64_t k, std::int64_t now_ns, DriveReading& out) noexcept = 0;
  /// Runs sample k over [t_k, t_k+1] with `torque` (m values) or the safe state; until_ns is
  /// the end of the sample (realtime), INT64_MAX in lockstep.
  virtual BackendStatus step(std::uint64_t k, DriveMode mode,
                             const Eigen::Ref<const Eigen::VectorXd>& torque,
                             std::int64_t until_ns) noexcept = 0;
  /// What the safe state does, for the fault texts ("zero torque", "quick stop on every drive").
  virtual const char* safe_action() const noexcept = 0;
};

inline constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();

}  // namespace pgpc::loop
