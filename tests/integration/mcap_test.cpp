// run.mcap of a lockstep run of the small deployment, opened by independent readers from npm
// (tests/mcap/check_run.js: @mcap/core, @foxglove/omgidl-parser, @foxglove/omgidl-serialization;
// deploy/run installs them into build/npm) and checked against the run's log.csv. Domain 227
// (deploy/launch takes domains up to 232: Fast DDS's ports 7400 + 250 d must fit in 16 bits).

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>

#include "child_process.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

namespace fs = std::filesystem;

TEST(McapRecording, IndependentReadersOpenTheRunAndAgreeWithLogCsv) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  const std::string modules = PGPC_NODE_MODULES;
  ASSERT_TRUE(fs::is_directory(modules + "/@mcap/core"))
      << "the npm readers are not installed in " << modules
      << " (deploy/run build installs them from tests/mcap/package-lock.json)";
  TempDir dir("mcap");
  ProcessSweeper sweeper(dir.path());
  const DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  LaunchOptions options;
  options.deploy = write_deploy_file(dir.file("small_sim.yaml"), deploy, 227);
  options.out_dir = dir.file("run");
  options.domain = 227;
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  ASSERT_FALSE(run.timed_out) << tail_lines(run.output, 40);
  ASSERT_TRUE(run.status.ok()) << run.status.describe() << "\n" << tail_lines(run.output, 40);

  const std::string mcap = dir.file("run/run.mcap");
  ASSERT_TRUE(fs::is_regular_file(mcap)) << "no " << mcap;
  EXPECT_FALSE(fs::exists(mcap + ".part")) << "the .part file stayed beside run.mcap";
  report_measurement("run_mcap_bytes", static_cast<double>(fs::file_size(mcap)), "B");
  const YAML::Node stats = load_json(dir.file("run/recorder.json"));
  const auto dropped = number_at(stats, "mcap_dropped");
  const auto messages = number_at(stats, "mcap_messages");
  ASSERT_TRUE(dropped && messages) << "recorder.json lacks mcap_dropped / mcap_messages";
  report_measurement("mcap_messages", *messages, "");
  report_measurement("mcap_dropped", *dropped, "");
  EXPECT_EQ(*dropped, 0.0);

  const std::string out = dir.file("check_run.log");
  ChildProcess check(
      {"node", source_path("tests/mcap/check_run.js"), "--modules", modules, dir.file("run")}, out,
      out);
  const auto status = check.wait_for(std::chrono::seconds(60));
  const std::string output = read_text_file(out);
  std::cout << output;
  ASSERT_TRUE(status.has_value()) << "check_run.js did not finish in 60 s";
  EXPECT_TRUE(status->ok()) << "check_run.js: " << status->describe() << "\n" << output;
}

}  // namespace
}  // namespace pgpc::it
