#pragma once
// Compares two run logs (log.csv of gpc_offline and of a DDS run) field by field.

#include <cstddef>
#include <string>
#include <vector>

#include "run/run_log.hpp"

namespace pgpc::it {

struct LogComparison {
  std::size_t rows_reference = 0;
  std::size_t rows_candidate = 0;
  /// Max |difference| over the rows both logs have, per field (infinity where one value is
  /// NaN and the other is not, or where the vector sizes differ).
  double max_t = 0.0;
  double max_reference = 0.0;
  double max_true_pose = 0.0;  ///< [m, m, rad]
  double max_estimate = 0.0;
  double max_fm = 0.0;
  double max_torque = 0.0;  ///< [N m]
  double max_sqrt_j = 0.0;
  std::size_t k_mismatches = 0;       ///< rows whose sample number differs
  std::size_t status_mismatches = 0;  ///< rows whose controller or allocation status differs
  /// The first row and field whose difference exceeds the tolerance ("" if none).
  std::string first_mismatch;
  /// The two files are the same bytes.
  bool byte_identical = false;

  /// The largest of all numeric differences.
  double max_any() const;
  /// One line for a failure message or RecordProperty.
  std::string describe() const;
};

/// Compares candidate against reference; `tolerance` only decides first_mismatch.
LogComparison compare_logs(const std::string& reference_csv, const std::string& candidate_csv,
                           double tolerance);

/// Max |difference| of two vectors (infinity if their sizes differ or NaN meets a number).
double max_abs_difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace pgpc::it
