// Bad input stops the launcher before a loop runs: it exits non-zero, its output names the
// file and the key, and no process is left behind.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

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

/// One case of the corpus tests/data/bad_configs/<case>/ (make_corpus.py writes it): the deploy
/// file and what its refusal must name.
struct BadCase {
  std::string name, deploy, file, key, reason;
};

std::vector<BadCase> corpus() {
  std::vector<BadCase> cases;
  const std::filesystem::path root = source_path("tests/data/bad_configs");
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    if (!entry.is_directory()) continue;
    BadCase c;
    c.name = entry.path().filename().string();
    c.deploy = (entry.path() / "deploy.yaml").string();
    std::istringstream expect(read_text_file((entry.path() / "expect").string()));
    std::string line;
    while (std::getline(expect, line)) {
      const auto colon = line.find(": ");
      const std::string field = line.substr(0, line.find(':'));
      const std::string value = colon == std::string::npos ? "" : line.substr(colon + 2);
      if (field == "file") c.file = value;
      if (field == "key") c.key = value;
      if (field == "reason") c.reason = value;
    }
    cases.push_back(c);
  }
  std::sort(cases.begin(), cases.end(),
            [](const BadCase& a, const BadCase& b) { return a.name < b.name; });
  return cases;
}

/// The refusal names the file, the key and the reason the case expects.
void expect_names(const BadCase& c, const std::string& output, const char* who) {
  EXPECT_NE(output.find(c.file), std::string::npos) << who << " does not name " << c.file << ":\n"
                                                    << output;
  if (!c.key.empty()) {
    EXPECT_NE(output.find(c.key + ":"), std::string::npos)
        << who << " does not name the key " << c.key << ":\n"
        << output;
  }
  if (!c.reason.empty()) {
    EXPECT_NE(output.find(c.reason), std::string::npos)
        << who << " does not say " << c.reason << ":\n"
        << output;
  }
}

TEST(BadConfig, ARealtimeCpuTheHostDoesNotHaveIsRefusedBeforeTheLoopStarts) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("bad_realtime_cpu");
  ProcessSweeper sweeper(dir.path());
  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  deploy.timing = TimingMode::kRealtime;
  deploy.realtime.process_cpus = {{"plant", {1023}}};  // syntactically right, on no host here
  const std::string file = write_deploy_file(dir.file("deploy.yaml"), deploy, 124);
  const std::string output = expect_refused(dir, sweeper, file, 124);
  EXPECT_NE(output.find("realtime cpus"), std::string::npos) << output;
  EXPECT_NE(output.find("[1023]"), std::string::npos) << output;
  EXPECT_NE(output.find(file), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("run/log.csv"))) << "a loop ran";
}

TEST(BadConfig, EveryFileOfTheCorpusIsRefusedByGpcOfflineAndByTheLauncher) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  const std::vector<BadCase> cases = corpus();
  ASSERT_GE(cases.size(), 40u) << "the corpus shrank";
  TempDir dir("bad_config_corpus");
  ProcessSweeper sweeper(dir.path());
  int refused_offline = 0, refused_launcher = 0;
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const RunOutcome offline = run_offline(c.deploy, dir.file("offline_" + c.name));
    EXPECT_FALSE(offline.timed_out);
    EXPECT_TRUE(offline.status.exited && offline.status.code == 3)
        << offline.status.describe() << "\n"
        << offline.output;
    refused_offline += offline.status.exited && offline.status.code == 3;
    expect_names(c, offline.output, "gpc_offline");
    LaunchOptions options;
    options.deploy = c.deploy;
    options.out_dir = dir.file("launch_" + c.name);
    options.domain = 119;  // nothing starts: the deployment is refused before any process
    options.wait = std::chrono::seconds(60);
    const RunOutcome launch = run_launcher(options, dir.file("launch_" + c.name + ".log"));
    EXPECT_TRUE(launch.status.exited && launch.status.code == 3) << launch.status.describe() << "\n"
                                                                 << launch.output;
    refused_launcher += launch.status.exited && launch.status.code == 3;
    expect_names(c, launch.output, "deploy/launch");
  }
  report_measurement("corpus_cases", static_cast<double>(cases.size()), "");
  report_measurement("refused_by_gpc_offline", refused_offline, "");
  report_measurement("refused_by_the_launcher", refused_launcher, "");
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

}  // namespace
}  // namespace pgpc::it
