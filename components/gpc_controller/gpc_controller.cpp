// gpc_controller: the GPC path controller (paper (6)-(16), core/control/path_controller.hpp) as
// a DDS process.
//
// Ports:
//   in   pgpc/drive_state        DriveState        sample k: q1 [rad], dq1 [rad/s], m each
//                                                  (true_pose is never read)
//   in   pgpc/reference          ReferenceWindow   window k: w(k+1..k+N) [m, m, rad], N n values;
//                                                  pose = w(k)
//   out  pgpc/generalized_force  GeneralizedForce  answer to k: u(k) (FM [N, N, N m] two-step,
//                                                  drive torques [N m] direct), pose and velocity
//                                                  estimate, sqrt_j, solver_status
//                                                  (ControllerStatus), state_stamp_ns echo
//   out  pgpc/status             ComponentStatus
//
// Per sample: take DriveState k, find ReferenceWindow k (kept by sample number; waits for it if
// it is not there yet), PathController::step, the following-error check of the pose estimate
// against w(k) and the frozen-encoder check (control/supervision.hpp, the deploy file's
// `following_error` and `frozen_encoder`), publish GeneralizedForce k. A lost path or a frozen
// encoder is FAULT on pgpc/status naming the sample (and the error or the drive), and
// solver_status kFollowingError / kEncoderFrozen (u = 0) for every later sample: the allocator
// then sends zero torque ("skipped") and the plant or bridge keeps its safe state to the end;
// exit 1. No heap allocation on
// that path apart from Fast DDS's own write() internals (components/dds/README.md).
//
//   gpc_controller --deploy FILE [--config FILE] [--domain N] [--out DIR]

#include <chrono>
#include <cstdint>

#include "control/controller_config.hpp"
#include "control/path_controller.hpp"
#include "control/supervision.hpp"
#include "dds/node.hpp"
#include "dds/node_message.hpp"
#include "reference_ring.hpp"
#include "robot/robot_config.hpp"

namespace pgpc {
namespace {

using dds::TakeResult;
using node::as_vector;
using node::valid_sequence;
using ull = unsigned long long;

int run_controller(node::Node& node) {
  const DeployConfig& deploy = node.deploy();
  const RobotModel model(load_robot_description(deploy.robot));
  const ControllerConfig config =
      load_controller_config(node.config_file(deploy.controller), model);
  PathController controller;
  controller.configure(model, config.gpc, deploy.Ts);
  const int m = model.arm_count();
  ReferenceRing references(model.dof(), controller.horizon());
  LoopSupervision supervision;
  supervision.configure(model, deploy.supervision, deploy.Ts);
  if (!supervision.following_error().enabled()) {
    dds::log_warn("following_error.enabled: false in %s: a lost path will not fault the run",
                  deploy.source.c_str());
  }
  if (!supervision.frozen_encoder().enabled()) {
    dds::log_warn("frozen_encoder.enabled: false in %s: a stuck encoder will not fault the run",
                  deploy.source.c_str());
  }

  node.start_dds();
  const bool lockstep = node.lockstep();
  dds::Reader<DriveState> states(
      node.participant(), dds::TopicTraits<DriveState>::profile(node.deploy().timing).reader);
  dds::Reader<ReferenceWindow> windows(
      node.participant(), dds::TopicTraits<ReferenceWindow>::profile(node.deploy().timing).reader);
  dds::Writer<GeneralizedForce> forces(
      node.participant(), dds::TopicTraits<GeneralizedForce>::profile(node.deploy().timing).writer);
  DriveState state = dds::make_sample<DriveState>();
  ReferenceWindow window = dds::make_sample<ReferenceWindow>();
  GeneralizedForce force = dds::make_sample<GeneralizedForce>();
  force.design(config.gpc.design == Design::kTwoStep ? DESIGN_TWO_STEP : DESIGN_DIRECT);
  ControllerOutput out;

  node.wait_for_peers(states, 1);   // the plant
  node.wait_for_peers(windows, 1);  // the planner
  node.wait_for_peers(forces, 2);   // the allocator and the recorder
  node.ready();

  std::uint64_t next = 0;  // samples below this are stale
  const auto take_windows = [&] {
    while (windows.take(window) == TakeResult::kSample) {
      const ReferenceRing::Put put = references.put(window, next);
      if (put != ReferenceRing::Put::kStored) {
        node.drop("ReferenceWindow %llu: %s", static_cast<ull>(window.sample()),
                  ReferenceRing::to_string(put));
      }
    }
  };
  // DriveState k usable for the next sample? Else dropped.
  const auto check_state = [&](const DriveState& candidate) -> bool {
    const std::uint64_t k = candidate.sample();
    if (k < next || (lockstep && k != next)) {
      node.drop("DriveState %llu: expected sample %llu", static_cast<ull>(k),
                static_cast<ull>(next));
      return false;
    }
    if (!candidate.valid() || !valid_sequence(dds::q1(candidate), m) ||
        !valid_sequence(dds::dq1(candidate), m)) {
      node.drop("DriveState %llu: invalid, or q1/dq1 not %d finite values", static_cast<ull>(k), m);
      return false;
    }
    return true;
  };
  bool started = false;
  // GeneralizedForce k from DriveState k and its window, into `force`.
  const auto control = [&](const ReferenceRing::Window& w) {
    const std::uint64_t k = state.sample();
    if (!started) {
      controller.reset(w.pose);  // the estimator's seed: the reference at the first sample
      started = true;
      node.running();
    }
    ControllerStatus status =
        controller.step(as_vector(dds::q1(state)), as_vector(dds::dq1(state)), w.w, w.v, out);
    status = supervision.check(k, as_vector(dds::q1(state)), controller, w.pose, status, out);
    if (supervision.faulted_now()) node.fault(supervision.describe());
    force.sample(k);
    force.state_stamp_ns(state.stamp_ns());
    node::assign(dds::u(force), out.u);
    node::assign(dds::pose_estimate(force), out.pose);
    node::assign(dds::velocity_estimate(force), out.velocity);
    force.sqrt_j(out.sqrt_J);
    force.solver_status(static_cast<std::uint32_t>(status));
    force.stamp_ns(dds::monotonic_ns());
  };
  const auto published = [&] {
    node.status().count_sample(force.sample());
    next = force.sample() + 1;
  };

  {  // the relay detaches its readers at the end: no callback runs during the flush
    // In Fast DDS's receive thread (node::SampleRelay), from either reader's callback, in both
    // timing modes (one wake-up per hop): a state whose window has not come yet is held until the
    // window's callback. In realtime a newer state replaces a held one, which is dropped and
    // counted, and a state held for more than one sample is dropped when the next callback comes
    // (as the WaitSet loop dropped it after one sample); in lockstep no newer state comes before
    // the answer.
    bool held = false;  // `state` waits for its window
    std::chrono::steady_clock::time_point held_since{};
    DriveState incoming = dds::make_sample<DriveState>();
    node::SampleRelay relay([&] {
      take_windows();
      for (;;) {
        if (!held || !lockstep) {
          if (states.take(incoming) == TakeResult::kSample) {
            if (!check_state(incoming)) continue;
            if (held) {
              if (incoming.sample() <= state.sample()) {  // a duplicate or an older one
                node.drop("DriveState %llu: not newer than the held DriveState %llu",
                          static_cast<ull>(incoming.sample()), static_cast<ull>(state.sample()));
                continue;
              }
              node.drop("DriveState %llu: no ReferenceWindow before DriveState %llu came",
                        static_cast<ull>(state.sample()), static_cast<ull>(incoming.sample()));
            }
            state = incoming;
            held = true;
            held_since = std::chrono::steady_clock::now();
            continue;
          }
          if (!held) return true;
        }
        if (!lockstep && std::chrono::steady_clock::now() - held_since > node.sample_period()) {
          // Realtime: its window did not come within one sample; the answer would be stale.
          node.drop("DriveState %llu: no ReferenceWindow within one sample",
                    static_cast<ull>(state.sample()));
          next = state.sample() + 1;
          held = false;
          continue;
        }
        const ReferenceRing::Window* w = references.find(state.sample());
        if (w == nullptr) return true;
        held = false;
        control(*w);
        if (!forces.write(force)) return false;  // to serve()
        published();
      }
    });
    relay.attach(windows);
    relay.attach(states);
    relay.serve(
        [&] {
          node.publish(forces, force);
          published();
        },
        [&] {
          node.check_peer(states.matched(), states.topic_name());
          if (lockstep && held &&
              std::chrono::steady_clock::now() - held_since > node::kLockstepTimeout) {
            throw node::Fault("no ReferenceWindow for sample " + std::to_string(state.sample()));
          }
        });
  }
  node.flush(forces);
  return supervision.faulted() ? node::kExitFault : node::kExitOk;
}

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run({"gpc_controller",
                          "The GPC path controller: DriveState k and "
                          "ReferenceWindow k in, GeneralizedForce k out."},
                         argc, argv, pgpc::run_controller);
}
