#include "drive_protocol/fault_codes.hpp"

#include <string_view>

namespace pgpc::drive_protocol {

const char* to_string(FaultCode code) noexcept {
  switch (code) {
    case FaultCode::kNone:
      return "none";
    case FaultCode::kOverTorqueRequest:
      return "over_torque_request";
    case FaultCode::kInternal:
      return "internal";
    case FaultCode::kEncoder:
      return "encoder";
    case FaultCode::kLinkErrors:
      return "link_errors";
    case FaultCode::kWatchdogTimeout:
      return "watchdog_timeout";
    case FaultCode::kFollowingError:
      return "following_error";
    case FaultCode::kInjected:
      return "injected";
    case FaultCode::kSessionRestart:
      return "session_restart";
  }
  return "unknown";
}

bool is_known_fault_code(std::uint16_t value) noexcept {
  return std::string_view(to_string(static_cast<FaultCode>(value))) != "unknown";
}

}  // namespace pgpc::drive_protocol
