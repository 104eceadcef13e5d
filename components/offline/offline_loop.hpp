#pragma once
// The whole closed loop in one process, in lockstep, with no DDS: planner, controller,
// allocator and plant called in turn, sample by sample. It is the reference the distributed
// system must reproduce, so every stage here is the same core object the DDS process runs.

#include <functional>
#include <vector>

#include "control/allocation_stage.hpp"
#include "control/path_controller.hpp"
#include "control/supervision.hpp"
#include "run/run_log.hpp"
#include "run/run_setup.hpp"
#include "sim/plant_simulator.hpp"

namespace pgpc {

struct LoopResult {
  RunLog log;
  RunInfo info;
  RunSummary summary;
  /// The supervision's fault in words (LoopSupervision::describe), empty without one.
  std::string fault;
  /// The continuous-time tracking error, at every sub-step of the plant (not only at the
  /// samples, where the criterion (9) weighs it): max |p(t) - p_ref(t)| (x, y) [m] and
  /// |phi(t) - phi_ref(t)| [rad], the reference the planned trajectory at the same t. Written
  /// to offline.json (the DDS recorder has no plant to ask, so summary.json stays the same).
  double max_intersample_error_m = 0.0;
  double max_intersample_orientation_error_rad = 0.0;
  std::vector<double> controller_step_us;  ///< wall-clock cost of each controller step
  std::vector<double> allocator_step_us;
  std::vector<double> plant_step_us;
  /// With compare_laws: per sample, both laws on the controller's own problem.
  struct LawComparison {
    std::vector<double> relative_difference;  ///< |u_classical - u_root| / |u_root|
    std::vector<double> dense_difference;     ///< |u_root,dense - u_root| / |u_root|
    std::vector<double> condition;            ///< cond(G^T G + lambda I + mu D^T D)
    std::vector<double> classical_us;
    std::vector<double> square_root_us;        ///< the structured recursion
    std::vector<double> square_root_dense_us;  ///< the dense QR of the condensed system
  } laws;
};

class OfflineLoop {
 public:
  /// compare_laws: also solve every sample's problem with both laws (diagnostic; slow).
  explicit OfflineLoop(const RunSetup& setup, bool compare_laws = false);
  /// progress(k, K, max error so far) every 100 samples, if given.
  LoopResult run(const std::function<void(long long, long long, double)>& progress = {});

 private:
  const RunSetup& setup_;
  PathController controller_;
  AllocationStage allocation_;
  PlantSimulator plant_;
  LoopSupervision supervision_;
  bool compare_laws_ = false;
  PredictiveLaw law_check_;
  Prediction law_problem_;  ///< the condensed form of the controller's problem (compare_laws)
};

}  // namespace pgpc
