// Results that survive a crash (issue 13): kill -9 of the recorder, and of the launcher, in the
// middle of a realtime run of the small robot's short path.
// - The recorder streams log.csv: what it flushed before the kill is a readable file of whole
//   rows from k = 0; summary.json is written by temp file and rename, so it is valid or absent.
// - A killed recorder fails the run: the launcher cross-checks the recorder's rows against the
//   plant's samples and exits non-zero.
// - A killed launcher: its children get SIGTERM (PR_SET_PDEATHSIG), survive the closed pipes
//   (SIGPIPE ignored) and stop cleanly; no process of the run remains and no shared memory of it.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

using namespace std::chrono_literals;

/// Lines of log.csv; every one must be whole (ends in a newline).
struct CsvFile {
  std::vector<std::string> lines;
  bool whole = true;
};

CsvFile read_csv(const std::string& path) {
  CsvFile out;
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!text.empty() && text.back() != '\n') out.whole = false;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) out.lines.push_back(line);
  return out;
}

std::size_t fields(const std::string& line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

/// Checks a log.csv left by a kill: a header, then rows k = 0, 1, ... each of the header's width.
void expect_readable_log(const std::string& path, std::size_t& rows) {
  const CsvFile csv = read_csv(path);
  ASSERT_FALSE(csv.lines.empty()) << path << " is empty (not even the header)";
  EXPECT_TRUE(csv.whole) << path << " ends in a partial line";
  ASSERT_EQ(csv.lines.front().rfind("k,t,", 0), 0u) << "header: " << csv.lines.front();
  const std::size_t width = fields(csv.lines.front());
  for (std::size_t r = 1; r < csv.lines.size(); ++r) {
    ASSERT_EQ(fields(csv.lines[r]), width) << "row " << r << ": " << csv.lines[r];
    ASSERT_EQ(csv.lines[r].rfind(std::to_string(r - 1) + ",", 0), 0u)
        << "row " << r << ": " << csv.lines[r];
  }
  rows = csv.lines.size() - 1;
}

/// summary.json is absent or valid JSON with its last key; no partial file.
void expect_whole_or_no_summary(const std::string& dir) {
  const std::string path = dir + "/summary.json";
  if (!std::filesystem::exists(path)) return;
  const YAML::Node summary = load_json(path);
  ASSERT_TRUE(summary) << path << " is not valid JSON";
  EXPECT_TRUE(summary["verdict"]) << path << " lacks its last key";
}

/// Waits until `path` has at least `rows` rows (header apart), up to `timeout`.
bool wait_for_rows(const std::string& path, std::size_t rows, std::chrono::seconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (read_csv(path).lines.size() > rows) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

pid_t find_process(const std::string& token, const std::string& name) {
  for (const pid_t pid : processes_with_token(token)) {
    if (process_name(pid) == name) return pid;
  }
  return -1;
}

LaunchOptions realtime_options(TempDir& dir, int domain) {
  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  deploy.timing = TimingMode::kRealtime;
  LaunchOptions options;
  options.deploy = write_deploy_file(dir.file("realtime.yaml"), deploy, domain);
  options.out_dir = dir.file("run");
  options.domain = domain;
  return options;
}

/// A realtime run of the small robot, started and under way: log.csv has 30 rows.
std::unique_ptr<ChildProcess> start_run(TempDir& dir, const LaunchOptions& options) {
  auto launcher = start_launcher(options, dir.file("launcher.log"));
  EXPECT_TRUE(wait_for_rows(options.out_dir + "/log.csv", 30, std::chrono::seconds(60)))
      << "log.csv never reached 30 rows\n"
      << tail_lines(read_text_file(dir.file("launcher.log")), 30);
  return launcher;
}

/// The data-sharing files that appeared since `before` (none may be left by a run).
std::vector<std::string> new_data_sharing_files(const std::set<std::string>& before) {
  std::vector<std::string> stale;
  for (const std::string& f : data_sharing_files()) {
    if (before.count(f) == 0) stale.push_back(f);
  }
  return stale;
}

TEST(Durability, ARecorderKilledMidRunLeavesItsRowsAndTheRunFails) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("durability_recorder");
  ProcessSweeper sweeper(dir.path());
  const std::set<std::string> shm_before = data_sharing_files();
  const LaunchOptions options = realtime_options(dir, 230);
  auto launcher = start_run(dir, options);
  ASSERT_FALSE(::testing::Test::HasFailure());
  const std::string log = options.out_dir + "/log.csv";
  const pid_t recorder = find_process(dir.path(), "recorder");
  ASSERT_GT(recorder, 0) << "no recorder process";
  ASSERT_EQ(::kill(recorder, SIGKILL), 0);
  const auto status = launcher->wait_for(60s);
  ASSERT_TRUE(status.has_value()) << "the launcher did not exit within 60 s of the kill";
  EXPECT_FALSE(status->ok()) << "the launcher exited 0 after the recorder was killed";
  report_measurement("launcher_exit", status->describe());

  std::size_t rows = 0;
  expect_readable_log(log, rows);
  report_measurement("rows_left_by_the_killed_recorder", static_cast<double>(rows), "");
  EXPECT_GE(rows, 30u);
  expect_whole_or_no_summary(options.out_dir);
  const std::string output = read_text_file(dir.file("launcher.log"));
  EXPECT_NE(output.find("recorder"), std::string::npos) << tail_lines(output, 20);
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
  const std::vector<std::string> stale = new_data_sharing_files(shm_before);
  EXPECT_TRUE(stale.empty()) << ::testing::PrintToString(stale);
}

TEST(Durability, ALauncherKilledMidRunLetsEveryProcessStopCleanly) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("durability_launcher");
  ProcessSweeper sweeper(dir.path());
  const std::set<std::string> shm_before = data_sharing_files();
  const LaunchOptions options = realtime_options(dir, 231);
  auto launcher = start_run(dir, options);
  ASSERT_FALSE(::testing::Test::HasFailure());
  const std::string log = options.out_dir + "/log.csv";
  ASSERT_EQ(::kill(launcher->pid(), SIGKILL), 0);  // the launcher only, not its children
  const auto status = launcher->wait_for(10s);
  ASSERT_TRUE(status.has_value());

  // Every child stops on its own (SIGTERM from the parent-death signal) within a few seconds.
  const auto until = std::chrono::steady_clock::now() + 15s;
  while (!processes_with_token(dir.path()).empty() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(processes_with_token(dir.path()).empty())
      << "still running 15 s after the launcher's death: "
      << ::testing::PrintToString(sweeper.leftovers());
  // Each stopped cleanly: its stats file written (only a process that ran to its end writes
  // it), none killed by SIGPIPE.
  for (const char* name :
       {"plant_simulator", "gpc_controller", "drive_allocator", "trajectory_planner", "recorder"}) {
    const YAML::Node stats = load_json(options.out_dir + "/" + name + ".json");
    EXPECT_TRUE(stats) << name << " wrote no stats file: it did not stop cleanly";
  }
  std::size_t rows = 0;
  expect_readable_log(log, rows);
  report_measurement("rows_after_the_launchers_death", static_cast<double>(rows), "");
  EXPECT_GE(rows, 30u);
  expect_whole_or_no_summary(options.out_dir);
  const std::vector<std::string> stale = new_data_sharing_files(shm_before);
  EXPECT_TRUE(stale.empty()) << ::testing::PrintToString(stale);
}

}  // namespace
}  // namespace pgpc::it
