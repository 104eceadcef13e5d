// Instruction counts of the core steps, repeatable whatever the machine's load: runs one
// workload of bench_problems.hpp a given number of times inside measured(), for
//   valgrind --tool=callgrind --toggle-collect='*measured*' build/bin/core_counts CASE CALLS
// (the total Ir of the run divided by CALLS is the cost of one call; core_counts.sh does it for
// every figure of the README). CASE:
//   law:SOLVER:N:TRACKING:DIRECT    the law alone (SOLVER 0 classical, 1 square root structured,
//                                   2 square root dense)
//   step:SOLVER:DIRECT:N:TRACKING   the controller step
//   plant:WITH_DRIVES               one plant sample

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "bench_problems.hpp"

namespace {

std::vector<long long> fields(const std::string& text) {
  std::vector<long long> out;
  std::size_t start = text.find(':');
  while (start != std::string::npos) {
    const std::size_t end = text.find(':', start + 1);
    out.push_back(std::atoll(text.substr(start + 1, end - start - 1).c_str()));
    start = end;
  }
  return out;
}

[[gnu::noinline]] void measured(const std::function<void()>& call, long long calls) {
  for (long long i = 0; i < calls; ++i) call();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pgpc;
  if (argc != 3) {
    std::fprintf(stderr, "usage: core_counts CASE CALLS (see core_counts.cpp)\n");
    return 2;
  }
  const std::string name = argv[1];
  const long long calls = std::atoll(argv[2]);
  const std::vector<long long> f = fields(name);
  const auto design = [](long long direct) {
    return direct != 0 ? Design::kDirect : Design::kTwoStep;
  };
  if (name.rfind("law:", 0) == 0 && f.size() == 4) {
    bench::LawSolve law(bench::solver_arg(f[0]), static_cast<int>(f[1]), f[2] != 0, design(f[3]));
    law.run();  // warm-up, outside the count
    measured([&] { law.run(); }, calls);
    std::printf("%s (%s): sqrt(J) %.6g\n", name.c_str(), law.label.c_str(), law.sqrt_J);
  } else if (name.rfind("step:", 0) == 0 && f.size() == 4) {
    bench::ControllerStep step(bench::solver_arg(f[0]), design(f[1]), static_cast<int>(f[2]),
                               f[3] != 0);
    step.run();
    measured([&] { step.run(); }, calls);
    std::printf("%s (%s): status %s\n", name.c_str(), step.label.c_str(),
                to_string(step.out.status));
  } else if (name.rfind("plant:", 0) == 0 && f.size() == 1) {
    bench::PlantStep plant(f[0] != 0, false);
    plant.run();
    measured([&] { plant.run(); }, calls);
    std::printf("%s (%s)\n", name.c_str(), plant.label.c_str());
  } else {
    std::fprintf(stderr, "core_counts: unknown case %s\n", name.c_str());
    return 2;
  }
  return 0;
}
