// The deploy file's `security` key: DDS Security on by default, off only when it says so, and
// its directory resolved to an absolute path (Fast DDS takes the files as file:// URIs).

#include <gtest/gtest.h>

#include <string>

#include "config/deploy_config.hpp"
#include "test_robots.hpp"

namespace pgpc {
namespace {

using test::source_path;

std::string write_deploy(const std::string& name, const std::string& security_yaml) {
  return test::write_small_deploy(name, security_yaml);
}

TEST(DeploySecurity, IsOnByDefaultEvenWithoutTheKey) {
  const DeployConfig d = load_deploy_config(write_deploy("no_security_key", ""));
  EXPECT_TRUE(d.security.enabled);
  EXPECT_TRUE(d.security.dir.empty());  // the DDS programs refuse to start without one
}

TEST(DeploySecurity, TheShippedDeploymentsAreSecureWithAnAbsoluteDirectory) {
  for (const char* file : {"deploy/sim.yaml", "deploy/hardware.yaml", "deploy/paper/fig3a.yaml",
                           "tests/deploy/small_sim.yaml"}) {
    SCOPED_TRACE(file);
    const DeployConfig d = load_deploy_config(source_path(file));
    EXPECT_TRUE(d.security.enabled);
    ASSERT_FALSE(d.security.dir.empty());
    EXPECT_EQ(d.security.dir.front(), '/');
    EXPECT_EQ(d.security.dir, source_path("build/security"));
  }
}

TEST(DeploySecurity, IsOffOnlyWhenTheFileSaysSo) {
  const DeployConfig d =
      load_deploy_config(write_deploy("security_off", "security: {enabled: false}\n"));
  EXPECT_FALSE(d.security.enabled);
}

TEST(DeploySecurity, AnUnknownKeyIsRefusedNamingIt) {
  try {
    load_deploy_config(write_deploy("security_typo", "security: {enabeld: false}\n"));
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("enabeld"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pgpc
