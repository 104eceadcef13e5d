#pragma once
// A lockstep launch of a deploy file against gpc_offline, sample for sample: the check of
// LockstepLaunch (lockstep_test.cpp) and of its SCHED_FIFO case (lockstep_fifo_test.cpp).

#include <ostream>

namespace pgpc::it {

struct PaperCase {
  const char* name;
  const char* deploy;  ///< relative to the source tree
  int domain;
  /// Run a copy of the file with `security: {enabled: false}`: the plain loop topics then go by
  /// data sharing with loans (components/dds/README.md), which must not change a byte either.
  bool security_off = false;
  /// `lockstep: {priority: N}`: every process at SCHED_FIFO N, which must not change a byte
  /// either; each process must report it in its stats.
  int fifo_priority = 0;
};

void PrintTo(const PaperCase& c, std::ostream* os);

/// Runs gpc_offline and deploy/launch on the case's deploy file; gtest failures on any
/// difference (rows, fields, statuses, log.csv and summary.json bytes, run.json's counts).
void expect_lockstep_reproduces_offline(const PaperCase& c);

}  // namespace pgpc::it
