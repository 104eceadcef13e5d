// Per-sample costs of the real-time steps (Google Benchmark). Numbers go to the README with the
// machine named; nothing here is asserted.

#include <benchmark/benchmark.h>

#include "central_difference.hpp"
#include "control/allocation_stage.hpp"
#include "control/controller_config.hpp"
#include "control/path_controller.hpp"
#include "robot/robot_config.hpp"
#include "sim/plant_config.hpp"
#include "sim/plant_simulator.hpp"

namespace {

using namespace pgpc;

const RobotModel& robot() {
  static const RobotModel model(
      load_robot_description(std::string(PGPC_SOURCE_DIR) + "/config/robots/planar_4rrr.yaml"));
  return model;
}

/// Drive angles of a pose just off home, as the encoders would give them.
Eigen::VectorXd measured_q1() {
  Eigen::VectorXd s(robot().coordinate_count());
  robot().physical_coordinates(Eigen::Vector3d(2e-3, -1e-3, 0.01), s);
  return s.segment(3, 4);
}

Solver solver_arg(int64_t arg) {
  return arg == 0 ? Solver::kClassical : arg == 1 ? Solver::kSquareRoot : Solver::kSquareRootDense;
}

/// The whole controller step (estimate, linearise, predict, solve). solver: 0 classical (11),
/// 1 square root structured (the default), 2 square root dense QR; tracking: 0 `criterion:
/// paper` (observer off, no velocity term), 1 the default tracking criterion (observer on).
void ControllerStep(benchmark::State& state) {
  ControllerSettings cs;
  cs.law.solver = solver_arg(state.range(0));
  cs.design = state.range(1) == 0 ? Design::kTwoStep : Design::kDirect;
  cs.law.horizon = static_cast<int>(state.range(2));
  const bool tracking = state.range(3) != 0;
  cs.criterion = tracking ? Criterion::kTracking : Criterion::kPaper;
  cs.observer.enabled = tracking;
  PathController c;
  c.configure(robot(), cs, 0.01);
  c.reset(Eigen::Vector3d::Zero());
  const Eigen::VectorXd q1 = measured_q1(), dq1 = Eigen::VectorXd::Constant(4, 0.01);
  const Eigen::VectorXd w = Eigen::VectorXd::Zero(cs.law.horizon * 3);
  ControllerOutput out;
  for (auto _ : state) {
    c.step(q1, dq1, w, w, out);
    benchmark::DoNotOptimize(out.u.data());
  }
  state.SetLabel(std::string(to_string(cs.law.solver)) +
                 (cs.design == Design::kTwoStep ? " two_step " : " direct ") +
                 to_string(cs.criterion));
}
BENCHMARK(ControllerStep)
    ->ArgNames({"solver", "direct", "N", "tracking"})
    ->ArgsProduct({{0, 1, 2}, {0}, {10}, {0, 1}})
    ->ArgsProduct({{0, 1, 2}, {1}, {10}, {1}})
    ->ArgsProduct({{1}, {0}, {5, 20, 40}, {0, 1}})
    ->ArgsProduct({{0, 2}, {0}, {40}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

/// A moving platform just off home and an input of the design, as the controller sees them.
Eigen::VectorXd operating_state() {
  Eigen::VectorXd X(6);
  X << 2e-3, -1e-3, 0.01, 0.04, 0.03, -0.2;
  return X;
}
Eigen::VectorXd operating_input(Design design) {
  return design == Design::kTwoStep ? Eigen::VectorXd(Eigen::Vector3d(0.2, -0.1, 0.01))
                                    : Eigen::VectorXd(Eigen::Vector4d(0.01, -0.02, 0.015, -0.01));
}

/// The law alone on the controller's problem at the operating point (two-step or direct, the
/// paper criterion or the tracking one's velocity rows, lambda 1e-12): solver 0 classical (11),
/// 1 square root structured, 2 square root dense QR (the references of issue 14).
void LawSolve(benchmark::State& state) {
  const Solver solver = solver_arg(state.range(0));
  const int N = static_cast<int>(state.range(1));
  const bool tracking = state.range(2) != 0;
  const Design design = state.range(3) == 0 ? Design::kTwoStep : Design::kDirect;
  Linearizer lin;
  lin.configure(robot(), design, 0.01);
  const Eigen::VectorXd X0 = operating_state(), u0 = operating_input(design);
  DiscreteModel dm;
  lin.linearize(X0, u0, dm);
  const int n = robot().dof(), nu = lin.input_size();
  Prediction p;
  resize_prediction(p, N, n, nu, tracking, true);
  predict(dm, X0, N, n, p);
  Eigen::VectorXd w = p.f, wv = tracking ? p.fv : Eigen::VectorXd();
  for (int j = 0; j < N; ++j) w.segment(j * n, n).array() += 1e-3 * (j + 1);
  LawSettings s;
  s.solver = solver;
  s.horizon = N;
  s.velocity_weight = tracking ? 4e-6 : 0.0;
  PredictiveLaw law;
  law.configure(s, n, nu);
  Eigen::VectorXd u(N * nu);
  double sqrt_J = 0.0;
  for (auto _ : state) {
    law.solve(p, w, wv, u0, u, sqrt_J);
    benchmark::DoNotOptimize(u.data());
  }
  state.SetLabel(std::string(to_string(solver)) + (tracking ? " tracking" : " paper") +
                 (design == Design::kTwoStep ? " two_step" : " direct"));
}
BENCHMARK(LawSolve)
    ->ArgNames({"solver", "N", "tracking", "direct"})
    ->ArgsProduct({{0, 1, 2}, {5, 10, 20, 40}, {0, 1}, {0}})
    ->ArgsProduct({{0, 1, 2}, {10}, {1}, {1}})
    ->Unit(benchmark::kMicrosecond);

/// One evaluation of (2): F(X, u) with every term of the reduced ODE.
void ReducedDynamics(benchmark::State& state) {
  const Design design = state.range(0) == 0 ? Design::kTwoStep : Design::kDirect;
  Linearizer lin;
  lin.configure(robot(), design, 0.01);
  const Eigen::VectorXd X0 = operating_state(), u0 = operating_input(design);
  StateVector F(6);
  for (auto _ : state) {
    lin.dynamics(X0, u0, F);
    benchmark::DoNotOptimize(F.data());
  }
  state.SetLabel(design == Design::kTwoStep ? "two_step" : "direct");
}
BENCHMARK(ReducedDynamics)->ArgName("direct")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// The linearisation alone: F and dF/dX at (X0, u0). Exact: one evaluation of (2) and its
/// derivatives (what Linearizer::linearize does); reference: the same evaluation plus
/// 2 (2n) = 12 more for central differences (what it did before issue 14).
void Linearization(benchmark::State& state) {
  const bool exact = state.range(0) == 0;
  const Design design = state.range(1) == 0 ? Design::kTwoStep : Design::kDirect;
  Linearizer lin;
  lin.configure(robot(), design, 0.01);
  const Eigen::VectorXd X0 = operating_state(), u0 = operating_input(design);
  const int n = robot().dof();
  StateVector F(2 * n);
  StateMatrix Ac = StateMatrix::Zero(2 * n, 2 * n);
  for (auto _ : state) {
    lin.dynamics(X0, u0, F);
    if (exact) {
      robot().reduced_acceleration_derivatives(
          lin.terms(), F.tail(n), u0.head(design == Design::kDirect ? u0.size() : 0),
          Ac.bottomLeftCorner(n, n), Ac.bottomRightCorner(n, n));
    } else {
      test::central_difference_state_jacobian(lin, X0, u0, Ac);
    }
    benchmark::DoNotOptimize(Ac.data());
  }
  state.SetLabel(std::string(exact ? "exact" : "central_difference") +
                 (design == Design::kTwoStep ? " two_step" : " direct"));
}
BENCHMARK(Linearization)
    ->ArgNames({"fd", "direct"})
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

/// Linearizer::linearize whole: the linearisation, Bc and c, and the ZOH exponential of (6).
void LinearizeAndDiscretize(benchmark::State& state) {
  const Design design = state.range(0) == 0 ? Design::kTwoStep : Design::kDirect;
  Linearizer lin;
  lin.configure(robot(), design, 0.01);
  const Eigen::VectorXd X0 = operating_state(), u0 = operating_input(design);
  DiscreteModel dm;
  for (auto _ : state) {
    lin.linearize(X0, u0, dm);
    benchmark::DoNotOptimize(dm.A.data());
  }
  state.SetLabel(design == Design::kTwoStep ? "two_step" : "direct");
}
BENCHMARK(LinearizeAndDiscretize)->ArgName("direct")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void AllocationStep(benchmark::State& state) {
  AllocationSettings s;
  s.antibacklash = state.range(0) != 0;
  s.signs = Eigen::Vector4d(1, -1, 1, -1);
  s.tau_min = 0.05;
  AllocationStage stage;
  stage.configure(robot(), s, Design::kTwoStep, 0.01);
  const Eigen::Vector3d pose(2e-3, -1e-3, 0.01), FM(0.2, -0.1, 0.01);
  StageResult out;
  for (auto _ : state) {
    stage.step(pose, FM, out);
    benchmark::DoNotOptimize(out.allocation.torque.data());
  }
  state.SetLabel(s.antibacklash ? "antibacklash" : "min_norm");
}
BENCHMARK(AllocationStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// One plant sample (step + measure) from rest at home under a small constant torque.
void run_plant(benchmark::State& state, bool dense_reference) {
  const std::string profile = state.range(0) == 0 ? "ideal" : "with_drives";
  const PlantConfig pc =
      load_plant_config(std::string(PGPC_SOURCE_DIR) + "/config/plants/" + profile + ".yaml");
  PlantSimulator plant;
  plant.configure(robot(), pc, 0.01, Eigen::Vector3d::Zero());
  plant.use_dense_reference(dense_reference);
  const Eigen::Vector4d torque(0.01, -0.01, 0.01, -0.01);
  Eigen::VectorXd q1(4), dq1(4);
  for (auto _ : state) {
    plant.step(torque);
    plant.measure(q1, dq1);
    benchmark::DoNotOptimize(q1.data());
  }
  state.SetLabel(profile + ", " + std::to_string(pc.substeps) + " sub-steps per Ts" +
                 (dense_reference ? ", dense reference solve" : ""));
}

void PlantStep(benchmark::State& state) { run_plant(state, false); }
BENCHMARK(PlantStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// The same plant with the dense reference route of (1) (the tests' reference).
void PlantStepDenseReference(benchmark::State& state) { run_plant(state, true); }
BENCHMARK(PlantStepDenseReference)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
