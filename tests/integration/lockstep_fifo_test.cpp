// Lockstep at SCHED_FIFO (`lockstep: {priority: 40}`, every process of the run) still
// reproduces gpc_offline byte for byte, and every process ran at that priority. In the realtime
// test binary: five SCHED_FIFO processes would starve tests running beside them.

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <cstring>
#include <string>
#include <thread>

#include "lockstep_check.hpp"

namespace pgpc::it {
namespace {

/// Empty if this process may set SCHED_FIFO `priority` (tried on a thread of its own), else why
/// not (an unprivileged user, a container without CAP_SYS_NICE).
std::string fifo_refused(int priority) {
  int error = 0;
  std::thread probe([&] {
    sched_param param{};
    param.sched_priority = priority;
    error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
  });
  probe.join();
  return error == 0 ? std::string() : std::string(std::strerror(error));
}

TEST(LockstepFifo, EveryProcessAtSchedFifoStillReproducesGpcOffline) {
  constexpr int kPriority = 40;
  const std::string refused = fifo_refused(kPriority);
  if (!refused.empty()) GTEST_SKIP() << "SCHED_FIFO " << kPriority << " refused here: " << refused;
  expect_lockstep_reproduces_offline(
      PaperCase{"fig3a_fifo", "deploy/sim.yaml", 133, false, kPriority});
}

}  // namespace
}  // namespace pgpc::it
