// RunLog on its own (issue 11): the summary's figures from hand-made rows, the verdict, and the
// streamed log.csv (CsvStream) byte for byte equal to write_csv's.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

#include "run/run_log.hpp"

namespace pgpc {
namespace {

LogRow row(long long k, double err_x, Eigen::Vector2d tau, const std::string& status = "ok",
           const std::string& allocation = "ok") {
  LogRow r;
  r.k = k;
  r.t = 0.01 * static_cast<double>(k);
  r.reference = Eigen::Vector3d(0.1, 0.0, 0.0);
  r.true_pose = Eigen::Vector3d(0.1 + err_x, 0.0, 0.001);
  r.estimate = Eigen::Vector3d(0.1 + err_x, 0.0, 0.0);
  r.FM = Eigen::Vector3d::Zero();
  r.torque = tau;
  r.sqrt_J = 1e-3;
  r.controller_status = status;
  r.allocation_status = allocation;
  return r;
}

TEST(RunLog, TheSummaryCountsErrorsSignChangesBeyondTheDeadbandAndLimitHits) {
  RunLog log;
  log.add(row(0, 0.0, {1.0, -1.0}));
  log.add(row(1, 3e-6, {-1.0, -1.0}));   // drive 0 changes sign
  log.add(row(2, -4e-6, {-1.0, 5e-5}));  // drive 1: 5e-5 is inside the deadband (1e-4 of 1 N m)
  log.add(row(3, 0.0, {-1.0, -5e-5}, "ok", "limit_hit"));
  const RunSummary s = log.summarize(0.5);
  EXPECT_EQ(s.samples, 4);
  EXPECT_NEAR(s.max_tracking_error_m, 4e-6, 1e-15);  // (0.1 + e) - 0.1 in doubles
  EXPECT_NEAR(s.rms_tracking_error_m, std::sqrt((9e-12 + 16e-12) / 4.0), 1e-15);
  EXPECT_DOUBLE_EQ(s.max_orientation_error_rad, 0.001);
  EXPECT_EQ(s.sign_changes_per_drive[0], 1);
  EXPECT_EQ(s.sign_changes_per_drive[1], 0);  // -1 -> 5e-5 -> -5e-5: all within the band at zero
  EXPECT_EQ(s.torque_sign_changes, 1);
  EXPECT_DOUBLE_EQ(s.max_abs_torque_increment_Nm, 2.0);
  EXPECT_EQ(s.limit_hit_samples, 1);
  EXPECT_TRUE(s.passed) << s.verdict;       // 1 of 4 at the limit, share 0.5 allowed
  EXPECT_FALSE(log.summarize(0.2).passed);  // 25 % > 20 %
}

TEST(RunLog, AFaultedSampleFailsTheRunNamingItAndMissingRowsAreCountedApart) {
  RunLog log;
  log.add(row(0, 0.0, {1.0, 1.0}));
  log.add(row(1, 0.0, {1.0, 1.0}, "missing", "missing"));
  log.add(row(2, 0.0, {0.0, 0.0}, "following_error", "skipped"));
  log.add(row(3, 0.0, {0.0, 0.0}, "following_error", "skipped"));
  const RunSummary s = log.summarize(0.05);
  EXPECT_EQ(s.missing_samples, 1);
  EXPECT_EQ(s.controller_faults, 2);
  EXPECT_TRUE(s.faulted);
  EXPECT_EQ(s.first_fault_sample, 2);
  EXPECT_EQ(s.first_fault, "following_error");
  EXPECT_FALSE(s.passed);
  EXPECT_NE(s.verdict.find("following_error"), std::string::npos) << s.verdict;
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(RunLog, TheStreamedCsvEqualsTheWrittenOneByteForByte) {
  RunLog log;
  for (long long k = 0; k < 5; ++k)
    log.add(row(k, 1e-7 * static_cast<double>(k), {0.1 * static_cast<double>(k), -1.0}));
  const std::string whole = ::testing::TempDir() + "run_log_whole.csv";
  const std::string streamed = ::testing::TempDir() + "run_log_streamed.csv";
  log.write_csv(whole);
  {
    CsvStream csv;
    csv.open(streamed, 3, 2);
    for (std::size_t r = 0; r < log.rows().size(); ++r) {
      csv.add(log.rows()[r]);
      if (r == 2) {
        csv.flush();  // what a reader (or a crash) sees now: the header and three whole rows
        const std::string now = read(streamed);
        EXPECT_EQ(std::count(now.begin(), now.end(), '\n'), 4);
        EXPECT_EQ(now, read(whole).substr(0, now.size()));
      }
    }
    csv.close();
  }
  EXPECT_EQ(read(streamed), read(whole));
  EXPECT_EQ(read(whole).rfind("k,t,ref_0", 0), 0u);
}

}  // namespace
}  // namespace pgpc
