// trajectory_planner: the planned trajectory (core/trajectory/trajectory.hpp) as the
// controller's preview windows, one per sample, as a DDS process.
//
// Ports:
//   in   pgpc/drive_state  DriveState       sample k (only k is used; q1/dq1 are checked)
//   out  pgpc/reference    ReferenceWindow  window j: w(j+1..j+N) = preview_window(j, N)
//                                           [m, m, rad] (N n values, pose-major), v the
//                                           planned velocities at the same samples; pose,
//                                           velocity, acceleration = the reference at sample j;
//                                           last = (j >= K - 1)
//   out  pgpc/status       ComponentStatus
//
// On DriveState k it makes sure windows k and k+1 (up to K - 1) are published, so from the second
// sample on the controller finds its window waiting. The horizon N is the controller's (its config
// file, processes.gpc_controller.config). It takes and writes in Fast DDS's receive thread
// (node::SampleRelay), as the controller and the allocator do.
//
//   trajectory_planner --deploy FILE [--config FILE] [--domain N] [--out DIR]

#include <algorithm>
#include <cstdint>

#include "control/controller_config.hpp"
#include "dds/node.hpp"
#include "dds/node_message.hpp"
#include "robot/robot_config.hpp"
#include "trajectory/trajectory.hpp"
#include "trajectory/trajectory_config.hpp"

namespace pgpc {
namespace {

using dds::TakeResult;
using node::valid_sequence;
using ull = unsigned long long;

int run_planner(node::Node& node) {
  const DeployConfig& deploy = node.deploy();
  const RobotModel model(load_robot_description(deploy.robot));
  const int n = model.dof(), m = model.arm_count();
  const Trajectory trajectory = Trajectory::plan(
      load_trajectory_config(node.config_file(deploy.trajectory), n), model, deploy.Ts);
  const int N = load_controller_config(deploy.controller, model).gpc.law.horizon;
  const auto K = static_cast<std::uint64_t>(trajectory.sample_count());

  node.start_dds();
  dds::Reader<DriveState> states(
      node.participant(), dds::TopicTraits<DriveState>::profile(node.deploy().timing).reader);
  dds::Writer<ReferenceWindow> windows(
      node.participant(), dds::TopicTraits<ReferenceWindow>::profile(node.deploy().timing).writer);
  DriveState state = dds::make_sample<DriveState>();
  ReferenceWindow window = dds::make_sample<ReferenceWindow>();
  window.dof(static_cast<std::uint32_t>(n));
  window.horizon(static_cast<std::uint32_t>(N));
  dds::w(window).resize(static_cast<std::size_t>(N * n));
  dds::v(window).resize(static_cast<std::size_t>(N * n));
  Eigen::Map<Eigen::VectorXd> w(dds::w(window).data(), N * n);
  Eigen::Map<Eigen::VectorXd> v(dds::v(window).data(), N * n);

  node.wait_for_peers(states, 1);   // the plant
  node.wait_for_peers(windows, 2);  // the controller and the recorder
  node.ready();

  // Window j into `window`.
  const auto fill_window = [&](std::uint64_t j) {
    const int ji = static_cast<int>(j);
    window.sample(j);
    trajectory.preview_window(ji, N, w);
    trajectory.preview_velocities(ji, N, v);
    node::assign(dds::pose(window), trajectory.pose(ji));
    node::assign(dds::velocity(window), trajectory.velocity(ji));
    node::assign(dds::acceleration(window), trajectory.acceleration(ji));
    window.last(j + 1 >= K);
    window.stamp_ns(dds::monotonic_ns());
  };

  std::uint64_t next_state = 0;   // states below this are stale
  std::uint64_t next_window = 0;  // the first window not yet published
  std::uint64_t window_end = 0;   // windows next_window .. window_end - 1 are due
  // DriveState k (in `state`): windows up to k + 1 become due; false: dropped.
  const auto accept_state = [&]() -> bool {
    const std::uint64_t k = state.sample();
    if (k < next_state || k > K || !valid_sequence(dds::q1(state), m) ||
        !valid_sequence(dds::dq1(state), m)) {
      node.drop("DriveState %llu: stale, beyond the trajectory, or q1/dq1 not %d finite values",
                static_cast<ull>(k), m);
      return false;
    }
    node.running();
    if (next_window < k) next_window = k;  // realtime: a skipped sample needs no window
    // Windows up to K - 1 only: the last sample's window has last = true, none comes after.
    window_end = std::max(window_end, std::min(k + 1, K - 1) + 1);
    node.status().count_sample(k);
    next_state = k + 1;
    return true;
  };

  {  // the relay detaches its readers at the end: no callback runs during the flush
    // In Fast DDS's receive thread (node::SampleRelay), in both timing modes, as the controller
    // and the allocator: one try at write(); a full KEEP_ALL history (lockstep) hands `window` to
    // this thread, which retries.
    node::SampleRelay relay([&] {
      for (;;) {
        while (next_window < window_end) {
          fill_window(next_window);
          if (!windows.write(window)) return false;  // to serve()
          ++next_window;
        }
        if (states.take(state) != TakeResult::kSample) return true;
        accept_state();
      }
    });
    relay.attach(states);
    relay.serve(
        [&] {
          node.publish(windows, window);
          ++next_window;
        },
        [&] { node.check_peer(states.matched(), states.topic_name()); });
  }
  node.flush(windows);
  return node::kExitOk;
}

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run({"trajectory_planner",
                          "The trajectory planner: DriveState k in, "
                          "ReferenceWindow k and k+1 out."},
                         argc, argv, pgpc::run_planner);
}
