#pragma once
// Helpers shared by the dds_* integration tests.

#include <chrono>
#include <cstdint>
#include <string>

#include "dds/participant.hpp"

namespace pgpc::dds::test_support {

inline constexpr std::chrono::milliseconds kMatchTimeout{5000};

/// Options for a test participant on its own domain (100..109 belong to the dds_* tests).
inline ParticipantOptions test_options(std::uint32_t domain_id, Transport transport,
                                       const std::string& name) {
  ParticipantOptions options;
  options.domain_id = domain_id;
  options.qos_file = PGPC_QOS_FILE;
  options.transport = transport;
  options.name = name;
  return options;
}

}  // namespace pgpc::dds::test_support
