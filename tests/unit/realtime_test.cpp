// Realtime hygiene (run/realtime.hpp) and the deploy file's `realtime` key: a thread is
// pinned to the CPUs the file names, a CPU the process cannot use is named before anything
// runs, and the keys are strict.

#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "config/deploy_config.hpp"
#include "run/realtime.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

std::string write_deploy(const std::string& name, const std::string& realtime_yaml,
                         const std::string& plant_extra = "") {
  return test::write_small_deploy(name, "timing: realtime\n" + realtime_yaml, plant_extra);
}

std::string refusal(const std::string& file) {
  try {
    load_deploy_config(file);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(RealtimeHygiene, PinsTheCallingThreadToTheListAndOnlyThatThread) {
  const std::vector<int> before = this_thread_cpus();
  ASSERT_FALSE(before.empty());
  std::vector<int> inside;
  std::vector<int> other_thread;
  std::thread pinned([&] {
    pin_this_thread({before.front()});
    inside = this_thread_cpus();
  });
  pinned.join();
  std::thread([&] { other_thread = this_thread_cpus(); }).join();
  EXPECT_EQ(inside, std::vector<int>{before.front()});
  EXPECT_EQ(other_thread, before) << "pinning one thread changed another's CPUs";
  EXPECT_EQ(this_thread_cpus(), before);
}

TEST(RealtimeHygiene, ACpuTheProcessCannotUseIsNamedBeforeAnythingIsPinned) {
  const std::vector<int> allowed = this_thread_cpus();
  EXPECT_EQ(cpus_unavailable(allowed), "");
  const std::string why = cpus_unavailable({allowed.front(), 1023});
  EXPECT_NE(why.find("[1023]"), std::string::npos) << why;
  EXPECT_NE(why.find(cpu_list_json(allowed)), std::string::npos) << why;
  std::thread([&] {
    try {
      pin_this_thread({1023});
      ADD_FAILURE() << "pinned to CPU 1023";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("[1023]"), std::string::npos) << e.what();
    }
  }).join();
}

TEST(RealtimeHygiene, ReportsTheResidentAndLockedMemory) {
  const MemoryFigures m = memory_figures();
  EXPECT_GT(m.vm_rss_kb, 0);
  EXPECT_GE(m.vm_lck_kb, 0);
  EXPECT_EQ(cpu_list_json({}), "[]");
  EXPECT_EQ(cpu_list_json({0, 3}), "[0, 3]");
}

TEST(RealtimeDeploy, DefaultsToFifoPriority40MemoryLockedAndNoPinning) {
  const DeployConfig d = load_deploy_config(write_deploy("realtime_default", ""));
  EXPECT_EQ(d.realtime.priority, 40);
  EXPECT_TRUE(d.realtime.lock_memory);
  EXPECT_TRUE(d.realtime.loop_cpus("gpc_controller").empty());
  EXPECT_TRUE(d.realtime.loop_cpus("plant_simulator").empty());
}

TEST(RealtimeDeploy, AProcessEntryOverridesTheListOfEveryLoop) {
  const DeployConfig d = load_deploy_config(
      write_deploy("realtime_cpus", "realtime: {priority: 60, lock_memory: false, cpus: [0]}\n",
                   ", cpus: [1, 2]"));
  EXPECT_EQ(d.realtime.priority, 60);
  EXPECT_FALSE(d.realtime.lock_memory);
  EXPECT_EQ(d.realtime.loop_cpus("gpc_controller"), std::vector<int>{0});
  EXPECT_EQ(d.realtime.loop_cpus("plant_simulator"), (std::vector<int>{1, 2}));
  EXPECT_EQ(d.realtime.loop_cpus("hardware_bridge"), (std::vector<int>{1, 2}));
}

TEST(RealtimeDeploy, BadValuesAreRefusedNamingTheKey) {
  struct Case {
    const char* yaml;
    const char* named;
  };
  for (const Case& c :
       {Case{"realtime: {cpus: [-1]}\n", "cpus"}, Case{"realtime: {cpus: [1024]}\n", "cpus"},
        Case{"realtime: {cpus: [0, 0]}\n", "listed twice"}, Case{"realtime: {cpus: []}\n", "empty"},
        Case{"realtime: {cpus: 1}\n", "list of CPU numbers"},
        Case{"realtime: {cpus: [1.5]}\n", "1.5"}, Case{"realtime: {priority: 99}\n", "priority"},
        Case{"realtime: {priority: -1}\n", "priority"}, Case{"realtime: {cpu: [0]}\n", "cpu"}}) {
    SCOPED_TRACE(c.yaml);
    const std::string why = refusal(write_deploy("realtime_bad", c.yaml));
    EXPECT_NE(why.find(c.named), std::string::npos) << why;
    EXPECT_NE(why.find("realtime_bad.yaml"), std::string::npos) << why;
  }
}

}  // namespace
}  // namespace pgpc
