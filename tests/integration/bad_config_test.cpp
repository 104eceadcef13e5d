// Bad input stops the launcher before a loop runs: it exits non-zero, its output names the
// file and the key, and no process is left behind.

#include <gtest/gtest.h>

#include <string>

#include "child_process.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

/// Launches `deploy_file` and checks the refusal; returns the launcher's output.
std::string expect_refused(const TempDir& dir, const ProcessSweeper& sweeper,
                           const std::string& deploy_file, int domain) {
  LaunchOptions options;
  options.deploy = deploy_file;
  options.out_dir = dir.file("run");
  options.domain = domain;
  options.wait = std::chrono::seconds(60);
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  report_measurement("launcher_exit", run.status.describe());
  report_measurement("launcher_wall_s", run.wall_s, "s");
  EXPECT_FALSE(run.timed_out) << "the launcher kept running on a bad config";
  EXPECT_FALSE(run.status.ok()) << "the launcher exited 0 on a bad config:\n" << run.output;
  EXPECT_TRUE(sweeper.leftovers().empty())
      << "left behind: " << ::testing::PrintToString(sweeper.leftovers());
  return run.output;
}

TEST(BadConfig, UnknownKeyInTheDeployFileIsRefusedNamingFileAndKey) {
  TempDir dir("bad_deploy_key");
  ProcessSweeper sweeper(dir.path());
  const DeployConfig deploy = load_deploy(source_path("deploy/sim.yaml"));
  const std::string file =
      write_deploy_file(dir.file("unknown_key.yaml"), deploy, 117, "colour_of_the_robot: blue\n");
  const std::string output = expect_refused(dir, sweeper, file, 117);
  EXPECT_NE(output.find(file), std::string::npos) << "the message does not name " << file << ":\n"
                                                  << output;
  EXPECT_NE(output.find("colour_of_the_robot"), std::string::npos)
      << "the message does not name the key:\n"
      << output;
}

TEST(BadConfig, NegativeLambdaInTheControllerConfigIsRefusedNamingFileAndKey) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("bad_lambda");
  ProcessSweeper sweeper(dir.path());
  DeployConfig deploy = load_deploy(source_path("deploy/sim.yaml"));
  std::string controller = read_text_file(deploy.controller);
  const std::string good = "lambda: 1.0e-12";
  const auto at = controller.find(good);
  ASSERT_NE(at, std::string::npos) << deploy.controller << " changed: no '" << good << "'";
  controller.replace(at, good.size(), "lambda: -1.0e-3");
  deploy.controller = dir.file("negative_lambda.yaml");
  write_text_file(deploy.controller, controller);
  const std::string file = write_deploy_file(dir.file("deploy.yaml"), deploy, 118);

  const std::string output = expect_refused(dir, sweeper, file, 118);
  EXPECT_NE(output.find(deploy.controller), std::string::npos)
      << "the message does not name " << deploy.controller << ":\n"
      << output;
  EXPECT_NE(output.find("lambda"), std::string::npos) << "the message does not name the key:\n"
                                                      << output;
}

}  // namespace
}  // namespace pgpc::it
