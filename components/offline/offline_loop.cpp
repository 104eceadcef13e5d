#include "offline_loop.hpp"

#include "config/config_node.hpp"

#include <chrono>
#include <string>

#include <Eigen/SVD>

namespace pgpc {

OfflineLoop::OfflineLoop(const RunSetup& setup, bool compare_laws)
    : setup_(setup), compare_laws_(compare_laws) {
  if (setup.deploy.plant_component != PlantComponent::kPlantSimulator) {
    throw ConfigError(setup.deploy.source +
                      ": processes.plant.component: the offline loop simulates "
                      "the robot; it needs a plant_simulator entry, got " +
                      to_string(setup.deploy.plant_component) +
                      " (run that deployment with deploy/launch)");
  }
  const RobotModel& model = *setup.model;
  const Eigen::VectorXd x0 = setup.trajectory->pose(0);
  controller_.configure(model, setup.controller.gpc, setup.deploy.Ts);
  controller_.reset(x0);
  allocation_.configure(model, setup.allocator.allocation, setup.controller.gpc.design,
                        setup.deploy.Ts);
  plant_.configure(*setup.plant_model, setup.plant, setup.deploy.Ts, x0);
  supervision_.configure(model, setup.deploy.supervision, setup.deploy.Ts);
  if (compare_laws_) {
    const LawSettings& law = controller_.settings().law;
    law_check_.configure(law, model.dof(), controller_.input_size());
    resize_prediction(law_problem_, law.horizon, model.dof(), controller_.input_size(),
                      law.velocity_weight > 0.0, true);
  }
}

namespace {
/// Both laws on the controller's problem of this sample; cond of the normal matrix.
/// The square root is the structured recursion (the controller's `square_root`), its dense
/// QR form timed beside it; the condensed form p is rebuilt from the controller's model form.
void compare_laws(PredictiveLaw& law, const PathController& c, const Eigen::VectorXd& w,
                  const Eigen::VectorXd& wv, Prediction& p, LoopResult::LawComparison& out) {
  using Clock = std::chrono::steady_clock;
  const Prediction& own = c.prediction();
  p.A = own.A;
  p.B = own.B;
  p.d = own.d;
  p.X0 = own.X0;
  condense(p);
  const Eigen::Index cols = p.G.cols();
  Eigen::VectorXd uc(cols), us(cols), ud(cols);
  double jc = 0, js = 0, jd = 0;
  const auto t0 = Clock::now();
  law.solve_classical(p, w, wv, c.input_before_step(), uc, jc);
  const auto t1 = Clock::now();
  law.solve_square_root_structured(p, w, wv, c.input_before_step(), us, js);
  const auto t2 = Clock::now();
  law.solve_square_root_dense(p, w, wv, c.input_before_step(), ud, jd);
  const auto t3 = Clock::now();
  out.classical_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  out.square_root_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
  out.square_root_dense_us.push_back(std::chrono::duration<double, std::micro>(t3 - t2).count());
  out.dense_difference.push_back((ud - us).norm() / std::max(us.norm(), 1e-300));
  out.relative_difference.push_back((uc - us).norm() / std::max(us.norm(), 1e-300));
  const LawSettings& s = law.settings();
  Eigen::MatrixXd H = p.G.transpose() * p.G;
  H.diagonal().array() += s.lambda;
  if (s.velocity_weight > 0.0) H += s.velocity_weight * p.Gv.transpose() * p.Gv;
  if (s.smoothing > 0.0) {
    const Eigen::Index nu = cols / s.horizon;
    Eigen::MatrixXd D = Eigen::MatrixXd::Identity(cols, cols);
    for (Eigen::Index i = nu; i < cols; ++i) D(i, i - nu) = -1.0;
    H += s.smoothing * D.transpose() * D;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(H);
  const auto& sv = svd.singularValues();
  out.condition.push_back(sv(0) / sv(sv.size() - 1));
}
}  // namespace

LoopResult OfflineLoop::run(const std::function<void(long long, long long, double)>& progress) {
  using Clock = std::chrono::steady_clock;
  const RobotModel& model = *setup_.model;
  const Trajectory& traj = *setup_.trajectory;
  const int n = model.dof(), m = model.arm_count(), N = controller_.horizon();
  const long long K = traj.sample_count();
  LoopResult result;
  result.info = run_info(setup_);
  result.log.reserve(static_cast<std::size_t>(K));
  result.controller_step_us.reserve(static_cast<std::size_t>(K));
  result.allocator_step_us.reserve(static_cast<std::size_t>(K));
  result.plant_step_us.reserve(static_cast<std::size_t>(K));

  Eigen::VectorXd q1(m), dq1(m), w(N * n), wv(N * n), zero_torque = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd x_ref(n), dx_ref(n), ddx_ref(n);
  ControllerOutput out;
  StageResult stage;
  double max_error = 0.0;
  // The plant's (and the bridge's) rule: the first sample without usable control starts the
  // safe state, zero torque to the end of the run, whatever is commanded later.
  bool safe_state = false;
  const auto us = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::micro>(b - a).count();
  };
  for (long long k = 0; k < K; ++k) {
    const int ki = static_cast<int>(k);
    plant_.measure(q1, dq1);
    traj.preview_window(ki, N, w);
    traj.preview_velocities(ki, N, wv);
    const auto t0 = Clock::now();
    ControllerStatus cs = controller_.step(q1, dq1, w, wv, out);
    const auto t1 = Clock::now();
    // Supervision, as gpc_controller does it: a lost path is the safe state from then on.
    cs = supervision_.check(static_cast<std::uint64_t>(k), q1, controller_, traj.pose(ki), cs, out);
    if (supervision_.faulted_now()) result.fault = supervision_.describe();
    if (compare_laws_ && usable(cs))
      compare_laws(law_check_, controller_, w, wv, law_problem_, result.laws);
    LogRow row;
    row.k = k;
    row.t = static_cast<double>(k) * setup_.deploy.Ts;
    row.reference = traj.pose(ki);
    row.true_pose = plant_.true_pose();
    row.estimate = out.pose;
    row.sqrt_J = out.sqrt_J;
    row.controller_status = to_string(cs);
    const auto t2 = Clock::now();
    // Without usable control the stage skips (zero torque), and the plant's safe state starts.
    if (allocation_.step(cs, out.pose, out.u, stage) == AllocationStatus::kSkipped)
      safe_state = true;
    row.allocation_status = to_string(stage.allocation.status);
    row.FM = stage.FM;
    row.torque = stage.allocation.torque;
    row.lost_sign = stage.allocation.lost_sign;
    const auto t3 = Clock::now();
    plant_.step(safe_state ? zero_torque : row.torque);
    const auto t4 = Clock::now();
    // Between the samples: the plant's sub-steps against the planned trajectory.
    const Eigen::MatrixXd& between = plant_.substep_poses();
    for (Eigen::Index j = 0; j < between.cols(); ++j) {
      traj.state_at(row.t + static_cast<double>(j + 1) * plant_.sub_step(), x_ref, dx_ref, ddx_ref);
      result.max_intersample_error_m = std::max(
          result.max_intersample_error_m, (between.col(j).head<2>() - x_ref.head<2>()).norm());
      if (n == 3) {
        result.max_intersample_orientation_error_rad = std::max(
            result.max_intersample_orientation_error_rad, std::abs(between(2, j) - x_ref(2)));
      }
    }
    result.controller_step_us.push_back(us(t0, t1));
    result.allocator_step_us.push_back(us(t2, t3));
    result.plant_step_us.push_back(us(t3, t4));
    max_error = std::max(max_error, (row.true_pose.head<2>() - row.reference.head<2>()).norm());
    result.log.add(std::move(row));
    if (progress && (k % 100 == 0 || k + 1 == K)) progress(k + 1, K, max_error);
  }
  result.summary = result.log.summarize(setup_.deploy.supervision.limit_hit_share);
  return result;
}

}  // namespace pgpc
