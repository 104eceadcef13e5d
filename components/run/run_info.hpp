#pragma once
// What a run was (summary.json's "run"): robot, trajectory, controller, plant, law and timing,
// from its set-up. The offline loop and the recorder write the same, so runs compare.

#include <string>

namespace pgpc {

struct RunSetup;

struct RunInfo {
  std::string robot;
  std::string trajectory;
  std::string controller;
  std::string plant;
  std::string solver;
  std::string criterion;  ///< tracking | paper
  bool observer = false;  ///< the disturbance observer on
  std::string design;
  std::string timing;
  int horizon = 0;
  double lambda = 0.0;
  double smoothing = 0.0;
  double Ts = 0.0;
  bool antibacklash = false;
};

RunInfo run_info(const RunSetup& setup);

}  // namespace pgpc
