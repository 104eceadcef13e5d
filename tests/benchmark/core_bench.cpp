// Per-sample costs of the real-time steps (Google Benchmark). Numbers go to the README with the
// machine named; nothing here is asserted.

#include <benchmark/benchmark.h>

#include "bench_problems.hpp"
#include "central_difference.hpp"
#include "control/allocation_stage.hpp"

namespace {

using namespace pgpc;
using bench::operating_input;
using bench::operating_state;
using bench::robot;
using bench::solver_arg;

/// The whole controller step (estimate, linearise, predict, solve). solver: 0 classical (11),
/// 1 square root structured (the default), 2 square root dense QR; tracking: 0 `criterion:
/// paper` (observer off, no velocity term), 1 the default tracking criterion (observer on).
void ControllerStep(benchmark::State& state) {
  bench::ControllerStep step(solver_arg(state.range(0)),
                             state.range(1) == 0 ? Design::kTwoStep : Design::kDirect,
                             static_cast<int>(state.range(2)), state.range(3) != 0);
  for (auto _ : state) {
    step.run();
    benchmark::DoNotOptimize(step.out.u.data());
  }
  state.SetLabel(step.label);
}
BENCHMARK(ControllerStep)
    ->ArgNames({"solver", "direct", "N", "tracking"})
    ->ArgsProduct({{0, 1, 2}, {0}, {10}, {0, 1}})
    ->ArgsProduct({{0, 1, 2}, {1}, {10}, {1}})
    ->ArgsProduct({{1}, {0}, {5, 20, 40}, {0, 1}})
    ->ArgsProduct({{0, 2}, {0}, {40}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

/// The law alone on the controller's problem at the operating point (two-step or direct, the
/// paper criterion or the tracking one's velocity rows, lambda 1e-12): solver 0 classical (11),
/// 1 square root structured, 2 square root dense QR (the references of issue 14).
void LawSolve(benchmark::State& state) {
  bench::LawSolve law(solver_arg(state.range(0)), static_cast<int>(state.range(1)),
                      state.range(2) != 0,
                      state.range(3) == 0 ? Design::kTwoStep : Design::kDirect);
  for (auto _ : state) {
    law.run();
    benchmark::DoNotOptimize(law.u.data());
  }
  state.SetLabel(law.label);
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
  bench::PlantStep plant(state.range(0) != 0, dense_reference);
  for (auto _ : state) {
    plant.run();
    benchmark::DoNotOptimize(plant.q1.data());
  }
  state.SetLabel(plant.label);
}

void PlantStep(benchmark::State& state) { run_plant(state, false); }
BENCHMARK(PlantStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// The same plant with the dense reference route of (1) (the tests' reference).
void PlantStepDenseReference(benchmark::State& state) { run_plant(state, true); }
BENCHMARK(PlantStepDenseReference)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
