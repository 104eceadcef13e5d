#include "log_compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "child_process.hpp"

namespace pgpc::it {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double abs_difference(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b) ? 0.0 : kInf;
  if (a == b) return 0.0;  // also equal infinities
  return std::fabs(a - b);
}

std::string format(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.3g", value);
  return buffer;
}

}  // namespace

double max_abs_difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return kInf;
  double d = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) d = std::max(d, abs_difference(a[i], b[i]));
  return d;
}

double LogComparison::max_any() const {
  return std::max(
      {max_t, max_reference, max_true_pose, max_estimate, max_fm, max_torque, max_sqrt_j});
}

std::string LogComparison::describe() const {
  return "rows " + std::to_string(rows_candidate) + " vs " + std::to_string(rows_reference) +
         "; max |diff|: true pose " + format(max_true_pose) + ", torque " + format(max_torque) +
         ", reference " + format(max_reference) + ", estimate " + format(max_estimate) + ", FM " +
         format(max_fm) + ", sqrt_J " + format(max_sqrt_j) + ", t " + format(max_t) +
         "; k mismatches " + std::to_string(k_mismatches) + ", status mismatches " +
         std::to_string(status_mismatches) + (byte_identical ? "; byte-identical" : "") +
         (first_mismatch.empty() ? "" : "; first: " + first_mismatch);
}

LogComparison compare_logs(const std::string& reference_csv, const std::string& candidate_csv,
                           double tolerance) {
  LogComparison c;
  const std::vector<LogRow> ref = read_log_csv(reference_csv);
  const std::vector<LogRow> cand = read_log_csv(candidate_csv);
  c.rows_reference = ref.size();
  c.rows_candidate = cand.size();
  const std::string ref_bytes = read_text_file(reference_csv);
  c.byte_identical = !ref_bytes.empty() && ref_bytes == read_text_file(candidate_csv);

  const auto note = [&](std::size_t row, const char* field, double diff) {
    if (c.first_mismatch.empty() && !(diff <= tolerance)) {
      c.first_mismatch =
          std::string("row ") + std::to_string(row) + " " + field + " differs by " + format(diff);
    }
    return diff;
  };
  const std::size_t rows = std::min(ref.size(), cand.size());
  for (std::size_t i = 0; i < rows; ++i) {
    const LogRow& a = ref[i];
    const LogRow& b = cand[i];
    if (a.k != b.k) {
      ++c.k_mismatches;
      if (c.first_mismatch.empty()) c.first_mismatch = "row " + std::to_string(i) + " k differs";
    }
    if (a.controller_status != b.controller_status || a.allocation_status != b.allocation_status) {
      ++c.status_mismatches;
      if (c.first_mismatch.empty()) {
        c.first_mismatch = "row " + std::to_string(i) + " status " + b.controller_status + "/" +
                           b.allocation_status + " instead of " + a.controller_status + "/" +
                           a.allocation_status;
      }
    }
    c.max_t = std::max(c.max_t, note(i, "t", abs_difference(a.t, b.t)));
    c.max_reference = std::max(c.max_reference,
                               note(i, "reference", max_abs_difference(a.reference, b.reference)));
    c.max_true_pose = std::max(c.max_true_pose,
                               note(i, "true pose", max_abs_difference(a.true_pose, b.true_pose)));
    c.max_estimate =
        std::max(c.max_estimate, note(i, "estimate", max_abs_difference(a.estimate, b.estimate)));
    c.max_fm = std::max(c.max_fm, note(i, "FM", max_abs_difference(a.FM, b.FM)));
    c.max_torque =
        std::max(c.max_torque, note(i, "torque", max_abs_difference(a.torque, b.torque)));
    c.max_sqrt_j = std::max(c.max_sqrt_j, note(i, "sqrt_J", abs_difference(a.sqrt_J, b.sqrt_J)));
  }
  return c;
}

}  // namespace pgpc::it
