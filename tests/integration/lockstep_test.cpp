// The distributed loop in lockstep (deploy/launch: five processes over loopback DDS)
// reproduces gpc_offline, the single-process reference, sample for sample
// (support/lockstep_check.hpp); the SCHED_FIFO case runs alone, in lockstep_fifo_test.cpp.

#include <gtest/gtest.h>

#include <string>

#include "lockstep_check.hpp"

namespace pgpc::it {
namespace {

class LockstepLaunch : public ::testing::TestWithParam<PaperCase> {};

TEST_P(LockstepLaunch, ReproducesGpcOfflineSampleForSample) {
  expect_lockstep_reproduces_offline(GetParam());
}

INSTANTIATE_TEST_SUITE_P(PaperFigures, LockstepLaunch,
                         ::testing::Values(PaperCase{"fig3a", "deploy/sim.yaml", 110},
                                           PaperCase{"fig3b", "deploy/paper/fig3b.yaml", 111},
                                           PaperCase{"fig4", "deploy/paper/fig4.yaml", 112},
                                           PaperCase{"fig3a_security_off", "deploy/sim.yaml", 214,
                                                     true}),
                         [](const ::testing::TestParamInfo<PaperCase>& param_info) {
                           return std::string(param_info.param.name);
                         });

}  // namespace
}  // namespace pgpc::it
