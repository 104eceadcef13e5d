// drive_allocator: drive torques from the controller's output by (17), with the antibacklash
// preload (core/control/allocation_stage.hpp), as a DDS process.
//
// Ports:
//   in   pgpc/generalized_force  GeneralizedForce  answer to k: u (n_u: FM [N, N, N m] two-step,
//                                                  drive torques [N m] direct), pose estimate
//                                                  [m, m, rad] (n), solver_status
//   out  pgpc/drive_command      DriveCommand      torques for [k, k+1] [N m] (m), fm
//                                                  [N, N, N m] (n, for the log),
//                                                  allocation_status, state_stamp_ns echo
//   out  pgpc/status             ComponentStatus
//
// Per sample: take GeneralizedForce k; if the controller's status is usable,
// AllocationStage::step(pose estimate, u); if not, zero torque and kAllocationSkipped. Publish
// DriveCommand k. No heap allocation on that path apart from Fast DDS's own write() internals.
//
//   drive_allocator --deploy FILE [--config FILE] [--domain N] [--out DIR]

#include <cstdint>
#include <cstdio>

#include "control/allocation_stage.hpp"
#include "control/controller_config.hpp"
#include "dds/node.hpp"
#include "dds/node_message.hpp"
#include "robot/robot_config.hpp"

namespace pgpc {
namespace {

static_assert(
    static_cast<std::uint32_t>(AllocationStatus::kSkipped) == kAllocationSkipped,
    "the skipped allocation status is the wire's kAllocationSkipped (idl/drive_command.idl)");

using dds::TakeResult;
using node::as_vector;
using node::valid_sequence;
using ull = unsigned long long;

/// "1+4" for the drives of a bit mask, into buf (no allocation).
void drive_list(std::uint32_t mask, char* buf, std::size_t size) noexcept {
  std::size_t used = 0;
  buf[0] = '\0';
  for (int i = 0; i < 32 && used + 4 < size; ++i) {
    if ((mask & (1u << i)) == 0) continue;
    const int n = std::snprintf(buf + used, size - used, used == 0 ? "%d" : "+%d", i);
    if (n > 0) used += static_cast<std::size_t>(n);
  }
}

int run_allocator(node::Node& node) {
  const DeployConfig& deploy = node.deploy();
  const RobotModel model(load_robot_description(deploy.robot));
  const ControllerConfig config = load_controller_config(node.config_file(deploy.allocator), model);
  AllocationStage stage;
  stage.configure(model, config.allocation, config.gpc.design, deploy.Ts);
  const int n = model.dof(), n_u = stage.input_size();
  const std::uint32_t design =  // GeneralizedForce.design: DESIGN_TWO_STEP or DESIGN_DIRECT
      config.gpc.design == Design::kTwoStep ? DESIGN_TWO_STEP : DESIGN_DIRECT;

  node.start_dds();
  const bool lockstep = node.lockstep();
  dds::Reader<GeneralizedForce> forces(
      node.participant(), dds::TopicTraits<GeneralizedForce>::profile(node.deploy().timing).reader);
  dds::Writer<DriveCommand> commands(
      node.participant(), dds::TopicTraits<DriveCommand>::profile(node.deploy().timing).writer);
  GeneralizedForce force = dds::make_sample<GeneralizedForce>();
  DriveCommand command = dds::make_sample<DriveCommand>();
  StageResult result;

  node.wait_for_peers(forces, 1);    // the controller
  node.wait_for_peers(commands, 2);  // the plant and the recorder
  node.ready();

  std::uint64_t next = 0;  // samples below this are stale
  // GeneralizedForce k (in `force`) checked and allocated into `command`; false: dropped.
  const auto allocate = [&]() -> bool {
    const std::uint64_t k = force.sample();
    if (k < next || (lockstep && k != next)) {
      node.drop("GeneralizedForce %llu: expected sample %llu", static_cast<ull>(k),
                static_cast<ull>(next));
      return false;
    }
    if (force.design() != design ||
        force.solver_status() > static_cast<std::uint32_t>(kLastControllerStatus)) {
      node.drop("GeneralizedForce %llu: other design or unknown solver_status %u",
                static_cast<ull>(k), static_cast<unsigned>(force.solver_status()));
      return false;
    }
    const bool usable_input = usable(static_cast<ControllerStatus>(force.solver_status()));
    if (usable_input &&
        (!valid_sequence(dds::u(force), n_u) || !valid_sequence(dds::pose_estimate(force), n))) {
      node.drop("GeneralizedForce %llu: u not %d or pose not %d finite values", static_cast<ull>(k),
                n_u, n);
      return false;
    }
    node.running();
    // Without usable control the stage skips: zero torque, kAllocationSkipped on the wire.
    stage.step(static_cast<ControllerStatus>(force.solver_status()),
               as_vector(dds::pose_estimate(force)), as_vector(dds::u(force)), result);
    node::assign(dds::torque(command), result.allocation.torque);
    node::assign(dds::fm(command), result.FM);
    command.allocation_status(static_cast<std::uint32_t>(result.allocation.status));
    command.lost_sign(result.allocation.lost_sign);
    if (result.allocation.lost_sign != 0) {
      char drives[64];
      drive_list(result.allocation.lost_sign, drives, sizeof drives);
      node.warn_throttled(
          "DriveCommand %llu: antibacklash: drive(s) %s (0-based) below their "
          "sign margin (smallest margin %.3g N m)",
          static_cast<ull>(k), drives, result.allocation.min_margin);
    }
    command.sample(k);
    command.state_stamp_ns(force.state_stamp_ns());
    command.stamp_ns(dds::monotonic_ns());
    return true;
  };
  const auto published = [&] {
    node.status().count_sample(command.sample());
    next = command.sample() + 1;
  };

  {  // the relay detaches its readers at the end: no callback runs during the flush
    // In Fast DDS's receive thread (node::SampleRelay), in both timing modes (one wake-up per
    // hop): one try at write(); a full KEEP_ALL history (lockstep, the recorder lagging) hands the
    // command to this thread, which retries.
    node::SampleRelay relay([&] {
      while (forces.take(force) == TakeResult::kSample) {
        if (!allocate()) continue;
        if (!commands.write(command)) return false;  // to serve()
        published();
      }
      return true;
    });
    relay.attach(forces);
    relay.serve(
        [&] {
          node.publish(commands, command);
          published();
        },
        [&] { node.check_peer(forces.matched(), forces.topic_name()); });
  }
  node.flush(commands);
  return node::kExitOk;
}

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run({"drive_allocator",
                          "The drive allocator (17): GeneralizedForce k in, "
                          "DriveCommand k (drive torques) out."},
                         argc, argv, pgpc::run_allocator);
}
