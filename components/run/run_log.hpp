#pragma once
// One row per sample of a closed-loop run, the CSV it is written as, and the summary.
// The offline loop and the DDS collector write the same files, so runs compare line by line.
// Rows are kept in memory (reserved up front) and written at the end: no I/O in the loop.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "run/run_info.hpp"

namespace pgpc {

struct LogRow {
  long long k = 0;
  double t = 0.0;
  Eigen::VectorXd reference;  ///< w(k) [m, rad]
  Eigen::VectorXd true_pose;  ///< evaluation only (empty from hardware)
  Eigen::VectorXd estimate;   ///< x^ from the drive angles
  Eigen::VectorXd FM;         ///< generalized forces realised [N, N, N m]
  Eigen::VectorXd torque;     ///< drive torques commanded [N m]
  double sqrt_J = 0.0;
  std::string controller_status;
  std::string allocation_status;
  std::uint32_t lost_sign = 0;  ///< antibacklash: bit i, drive i below its sign margin
};

/// A torque sign change counts only where both torques exceed this share of the drive's peak
/// |tau| over the run (summary.json torque_sign_changes, the sign-change figures).
inline constexpr double kSignChangeDeadband = 1e-4;

struct RunSummary {
  long long samples = 0;
  double max_tracking_error_m = 0.0;  ///< max |p_true - p_ref| over the run (x, y)
  double rms_tracking_error_m = 0.0;
  double max_orientation_error_rad = 0.0;
  double max_estimate_error_m = 0.0;  ///< max |p_est - p_true|
  /// False where no true pose is known (hardware): the true-pose errors are then not measured
  /// and written as null, never as a misleading 0.
  bool true_pose_known = false;
  /// max and RMS |p_est - p_ref|: the error the drives' encoders show, measurable on hardware.
  double max_estimated_tracking_error_m = 0.0;
  double rms_estimated_tracking_error_m = 0.0;
  double max_abs_torque_Nm = 0.0;
  double max_abs_torque_increment_Nm = 0.0;
  long long torque_sign_changes = 0;  ///< beyond the deadband kSignChangeDeadband
  std::vector<long long> sign_changes_per_drive;
  std::vector<double> max_abs_torque_per_drive;
  double max_sqrt_J = 0.0;
  long long controller_faults = 0;        ///< samples whose controller status was not usable
  long long allocation_not_ok = 0;        ///< samples whose allocation status was not ok
  long long missing_samples = 0;          ///< rows with a part the recorder never heard (realtime)
  long long limit_hit_samples = 0;        ///< allocations at the torque limits (FM scaled down)
  long long sign_infeasible_samples = 0;  ///< antibacklash could not hold every sign
  std::vector<long long> lost_sign_per_drive;  ///< samples each drive was below its margin
  /// The run faulted: a sample without usable control (following error, estimate, solver...),
  /// or a component's FAULT (added by the recorder). first_fault_sample/first_fault say where.
  bool faulted = false;
  long long first_fault_sample = -1;
  std::string first_fault;  ///< controller status of that sample, e.g. following_error
  /// The verdict: false when faulted or when the allocations were at the limits in more than
  /// limit_hit_share of the samples; `verdict` says why in one line ("ok" when passed).
  double limit_hit_share = 0.05;
  bool passed = true;
  std::string verdict = "ok";
};

/// log.csv written as it grows (the recorder): the header at open(), rows buffered by add()
/// and written by flush() in one write(2) of whole lines, so a process killed at any moment
/// leaves a readable file of the rows flushed so far. The bytes equal write_csv's.
class CsvStream {
 public:
  CsvStream() = default;
  ~CsvStream();
  CsvStream(const CsvStream&) = delete;
  CsvStream& operator=(const CsvStream&) = delete;

  void open(const std::string& path, Eigen::Index n, Eigen::Index m);  ///< throws
  void add(const LogRow& row);
  void flush();  ///< throws on a failed write
  void close();  ///< flush and fsync
  std::uint64_t rows() const { return rows_; }

 private:
  std::string path_;
  Eigen::Index n_ = 0, m_ = 0;
  int fd_ = -1;
  std::string buffer_;
  std::uint64_t rows_ = 0;
};

class RunLog {
 public:
  void reserve(std::size_t rows) { rows_.reserve(rows); }
  void add(LogRow row) { rows_.push_back(std::move(row)); }
  const std::vector<LogRow>& rows() const { return rows_; }

  /// limit_hit_share: the deploy file's supervision.limit_hit_share (the verdict's bound).
  RunSummary summarize(double limit_hit_share) const;
  /// Sets passed and verdict from faulted and the limit-hit share (call again after faulted
  /// changed, e.g. when the recorder adds a component's FAULT).
  static void judge(RunSummary& s);
  /// Writes DIR/log.csv (%.17g, so a run can be compared to the last bit), whole or not at
  /// all (a temp file renamed).
  void write_csv(const std::string& path) const;
  /// summary.json, by temp file and rename: a crash leaves the old file or none, never part.
  static void write_summary_json(const std::string& path, const RunInfo& info, const RunSummary& s);
  /// log.csv's header line and one row line, as write_csv writes them (n pose, m drives).
  static std::string csv_header(Eigen::Index n, Eigen::Index m);
  static void append_csv_row(std::string& out, const LogRow& row, Eigen::Index n, Eigen::Index m);

 private:
  std::vector<LogRow> rows_;
};

/// The log.csv column lost_sign: the 0-based drives of a mask joined by '+' ("1+4"), "" for 0.
std::string lost_sign_text(std::uint32_t mask);
std::uint32_t parse_lost_sign(const std::string& text);

/// Reads a log.csv back (the integration tests compare two runs).
std::vector<LogRow> read_log_csv(const std::string& path);

}  // namespace pgpc
