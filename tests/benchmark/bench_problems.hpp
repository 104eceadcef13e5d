#pragma once
// The workloads of core_bench (Google Benchmark, wall and CPU time) and core_counts (a fixed
// number of calls, for instruction counts under callgrind): one definition of each problem, so
// both programs measure the same thing.

#include <string>

#include "control/controller_config.hpp"
#include "control/path_controller.hpp"
#include "robot/robot_config.hpp"
#include "sim/plant_config.hpp"
#include "sim/plant_simulator.hpp"

namespace pgpc::bench {

inline const RobotModel& robot() {
  static const RobotModel model(
      load_robot_description(std::string(PGPC_SOURCE_DIR) + "/config/robots/planar_4rrr.yaml"));
  return model;
}

/// Drive angles of a pose just off home, as the encoders would give them.
inline Eigen::VectorXd measured_q1() {
  Eigen::VectorXd s(robot().coordinate_count());
  robot().physical_coordinates(Eigen::Vector3d(2e-3, -1e-3, 0.01), s);
  return s.segment(3, 4);
}

/// A moving platform just off home and an input of the design, as the controller sees them.
inline Eigen::VectorXd operating_state() {
  Eigen::VectorXd X(6);
  X << 2e-3, -1e-3, 0.01, 0.04, 0.03, -0.2;
  return X;
}
inline Eigen::VectorXd operating_input(Design design) {
  return design == Design::kTwoStep ? Eigen::VectorXd(Eigen::Vector3d(0.2, -0.1, 0.01))
                                    : Eigen::VectorXd(Eigen::Vector4d(0.01, -0.02, 0.015, -0.01));
}

/// 0 classical (11), 1 square root structured (the default), 2 square root dense QR.
inline Solver solver_arg(long long arg) {
  return arg == 0 ? Solver::kClassical : arg == 1 ? Solver::kSquareRoot : Solver::kSquareRootDense;
}

/// The law alone on the controller's problem at the operating point (lambda 1e-12; the paper
/// criterion, or the tracking one's velocity rows with q_v = (0.2 Ts)^2).
struct LawSolve {
  LawSolve(Solver solver, int N, bool tracking, Design design) {
    Linearizer lin;
    lin.configure(robot(), design, 0.01);
    const Eigen::VectorXd X0 = operating_state();
    u_prev = operating_input(design);
    DiscreteModel dm;
    lin.linearize(X0, u_prev, dm);
    const int n = robot().dof(), nu = lin.input_size();
    resize_prediction(p, N, n, nu, tracking, true);
    predict(dm, X0, N, n, p);
    w = p.f;
    wv = tracking ? p.fv : Eigen::VectorXd();
    for (int j = 0; j < N; ++j) w.segment(j * n, n).array() += 1e-3 * (j + 1);
    LawSettings s;
    s.solver = solver;
    s.horizon = N;
    s.velocity_weight = tracking ? 4e-6 : 0.0;
    law.configure(s, n, nu);
    u.setZero(N * nu);
    label = std::string(to_string(solver)) + (tracking ? " tracking" : " paper") +
            (design == Design::kTwoStep ? " two_step" : " direct");
  }
  void run() noexcept { law.solve(p, w, wv, u_prev, u, sqrt_J); }

  Prediction p;
  Eigen::VectorXd w, wv, u_prev, u;
  PredictiveLaw law;
  double sqrt_J = 0.0;
  std::string label;
};

/// The whole controller step (estimate, linearise, predict, solve) on a constant measurement;
/// tracking: the default criterion (velocity term, observer on), else `criterion: paper`
/// (observer off, no velocity term).
struct ControllerStep {
  ControllerStep(Solver solver, Design design, int N, bool tracking) {
    ControllerSettings cs;
    cs.law.solver = solver;
    cs.design = design;
    cs.law.horizon = N;
    cs.criterion = tracking ? Criterion::kTracking : Criterion::kPaper;
    cs.observer.enabled = tracking;
    controller.configure(robot(), cs, 0.01);
    controller.reset(Eigen::Vector3d::Zero());
    q1 = measured_q1();
    dq1 = Eigen::VectorXd::Constant(4, 0.01);
    w = Eigen::VectorXd::Zero(N * 3);
    label = std::string(to_string(solver)) +
            (design == Design::kTwoStep ? " two_step " : " direct ") + to_string(cs.criterion);
  }
  void run() noexcept { controller.step(q1, dq1, w, w, out); }

  PathController controller;
  Eigen::VectorXd q1, dq1, w;
  ControllerOutput out;
  std::string label;
};

/// One plant sample (step + measure) from rest at home under a small constant torque.
struct PlantStep {
  PlantStep(bool with_drives, bool dense_reference) {
    const std::string profile = with_drives ? "with_drives" : "ideal";
    const PlantConfig pc =
        load_plant_config(std::string(PGPC_SOURCE_DIR) + "/config/plants/" + profile + ".yaml");
    plant.configure(robot(), pc, 0.01, Eigen::Vector3d::Zero());
    plant.use_dense_reference(dense_reference);
    label = profile + ", " + std::to_string(pc.substeps) + " sub-steps per Ts" +
            (dense_reference ? ", dense reference solve" : "");
  }
  void run() noexcept {
    plant.step(torque);
    plant.measure(q1, dq1);
  }

  PlantSimulator plant;
  Eigen::Vector4d torque{0.01, -0.01, 0.01, -0.01};
  Eigen::VectorXd q1 = Eigen::VectorXd::Zero(4), dq1 = Eigen::VectorXd::Zero(4);
  std::string label;
};

}  // namespace pgpc::bench
