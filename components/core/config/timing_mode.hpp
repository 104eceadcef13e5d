#pragma once
// The deploy file's `timing`: lockstep (every sample waits for the one before, no wall clock)
// or realtime (the sample clock's owner sets the pace). The DDS glue picks QoS profiles by it.

namespace pgpc {

enum class TimingMode { kLockstep, kRealtime };

}  // namespace pgpc
