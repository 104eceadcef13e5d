#include "simulated_drives.hpp"

namespace pgpc::loop {

void SimulatedDrives::configure(const RobotModel& model, const PlantConfig& config, double Ts,
                                const Eigen::Ref<const Eigen::VectorXd>& initial_pose) {
  plant_.configure(model, config, Ts, initial_pose);
  zero_ = Eigen::VectorXd::Zero(model.arm_count());
}

void SimulatedDrives::measure(std::uint64_t, std::int64_t, DriveReading& out) noexcept {
  plant_.measure(out.q1, out.dq1);
  out.true_pose = plant_.true_pose();
  out.valid = true;
}

BackendStatus SimulatedDrives::step(std::uint64_t, DriveMode mode,
                                    const Eigen::Ref<const Eigen::VectorXd>& torque,
                                    std::int64_t) noexcept {
  if (mode == DriveMode::kSafe) {
    plant_.step(zero_);
  } else {
    plant_.step(torque);
  }
  return BackendStatus::kOk;
}

}  // namespace pgpc::loop
