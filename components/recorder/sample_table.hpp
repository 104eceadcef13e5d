#pragma once
// What the recorder has heard of each sample k on the four loop topics, and the RunLog rows
// it makes of them, exactly as OfflineLoop makes its rows:
//   reference          ReferenceWindow k  pose (= w(k))
//   true_pose          DriveState k       true_pose (empty from hardware)
//   estimate, sqrt_J,  GeneralizedForce k pose_estimate, sqrt_j, to_string(ControllerStatus)
//   controller_status
//   FM, torque,        DriveCommand k     fm, torque, to_string(AllocationStatus) or "skipped"
//   allocation_status
// Rows are taken in order as they settle (take_rows), so that the recorder streams log.csv: a
// row settles when all four parts are in, or when the plant is `lag` samples past it (what is
// still missing then is missing for good; a part that comes later is ignored and counted).
// A sample whose force or command never arrived (realtime, or a run stopped early) still gets
// its row: estimate, FM and sqrt_J NaN, the torque of the row before (the plant holds the last
// command), statuses "missing". Without its reference or state the row has no true pose, so
// the summary does not count it as tracked.
//
// One thread per topic calls put(); any thread reads. A mutex guards the table (the recorder
// is not in the loop: in lockstep a KEEP_ALL reader of 64 samples holds the loop back only if
// the recorder falls that far behind).

#include <cstdint>
#include <mutex>
#include <vector>

#include <Eigen/Core>

#include "dds/topics.hpp"
#include "run/run_log.hpp"

namespace pgpc {

class SampleTable {
 public:
  /// K samples of a robot with n platform coordinates and m drives.
  SampleTable(int n, int m, std::uint64_t K);

  // From the topic threads; a message for k >= K, of the wrong size, or a second one for the
  // same k is ignored (and counted).
  void put(const ReferenceWindow& message);
  void put(const DriveState& message);
  void put(const GeneralizedForce& message);
  void put(const DriveCommand& message);

  /// Samples 0.. with a DriveState in a row from 0 (the plant's progress as heard).
  std::uint64_t states() const;
  /// 1 + the newest DriveState's sample: the rows of the run as heard, gaps included (a state
  /// lost in realtime is a row marked missing, not the end of the log).
  std::uint64_t heard() const;
  /// True when every sample below `count` has all four parts.
  bool complete(std::uint64_t count) const;
  /// Leading samples with reference and state, and the max planar tracking error over them.
  struct Progress {
    std::uint64_t samples = 0;
    double max_error_m = 0.0;
  };
  Progress progress();

  /// The rows that may be written: from written() on, each complete or `lag` samples behind
  /// the newest DriveState heard.
  std::uint64_t settled(std::uint64_t lag) const;
  /// Appends rows written()..upto-1 (t = k Ts) to `log`; `incomplete` counts those with a part
  /// missing. Parts for those rows are ignored from then on.
  void take_rows(std::uint64_t upto, double Ts, RunLog& log, std::uint64_t& incomplete);
  std::uint64_t written() const;
  std::uint64_t ignored() const;

 private:
  struct Entry {
    bool has_reference = false, has_state = false, has_force = false, has_command = false;
    Eigen::VectorXd reference, true_pose, estimate, fm, torque;
    double sqrt_j = 0.0;
    std::uint32_t controller_status = 0;
    std::uint32_t allocation_status = 0;
    std::uint32_t lost_sign = 0;
  };
  Entry* entry(std::uint64_t k);  // nullptr beyond K (counted)

  int n_, m_;
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
  std::uint64_t ignored_ = 0;
  std::uint64_t written_ = 0;       // rows taken by take_rows
  std::uint64_t newest_state_ = 0;  // 1 + the newest DriveState's sample
  Eigen::VectorXd held_;            // the torque of the last row taken
  Progress progress_;               // advanced by progress()
};

}  // namespace pgpc
