#pragma once
// DriveBackend = the simulated robot (core/sim/plant_simulator.hpp): measure() reads the
// encoders (PlantSimulator::measure) and the true pose; step() integrates the DAE (1) over one
// sample with the command's torques, or with zero torque in the safe state.

#include <Eigen/Core>

#include "drive_backend.hpp"
#include "sim/plant_simulator.hpp"

namespace pgpc::loop {

class SimulatedDrives final : public DriveBackend {
 public:
  /// PlantSimulator::configure (allocates, throws on bad config).
  void configure(const RobotModel& model, const PlantConfig& config, double Ts,
                 const Eigen::Ref<const Eigen::VectorXd>& initial_pose);

  void measure(std::uint64_t k, std::int64_t now_ns, DriveReading& out) noexcept override;
  BackendStatus step(std::uint64_t k, DriveMode mode,
                     const Eigen::Ref<const Eigen::VectorXd>& torque,
                     std::int64_t until_ns) noexcept override;
  const char* safe_action() const noexcept override { return "zero torque"; }

  const PlantSimulator& plant() const noexcept { return plant_; }
  int drive_count() const noexcept { return static_cast<int>(zero_.size()); }

 private:
  PlantSimulator plant_;
  Eigen::VectorXd zero_;
};

}  // namespace pgpc::loop
