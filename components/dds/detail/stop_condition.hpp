#pragma once
// Private to pgpc_dds: the GuardCondition that request_stop() and the signal watcher trigger.

namespace eprosima::fastdds::dds {
class GuardCondition;
}  // namespace eprosima::fastdds::dds

namespace pgpc::dds::detail {

/// Process-wide, never destroyed (a signal may arrive during static destruction).
eprosima::fastdds::dds::GuardCondition& stop_condition() noexcept;

}  // namespace pgpc::dds::detail
