#pragma once
// Results of the Reader's hot-path calls.

namespace pgpc::dds {

enum class TakeResult {
  kSample,       ///< a sample was taken into the caller's object
  kNoData,       ///< nothing unread
  kOutOfBounds,  ///< a sample arrived with a sequence longer than its IDL bound; dropped
  kError,        ///< Fast DDS failed (deserialization or internal error); nothing taken
};

enum class WaitResult {
  kReady,    ///< an unread sample is there: take() it
  kTimeout,  ///< nothing arrived within the timeout
  kStopped,  ///< a stop was requested (signal or request_stop())
  kError,    ///< the WaitSet failed
};

const char* to_string(TakeResult result) noexcept;
const char* to_string(WaitResult result) noexcept;

}  // namespace pgpc::dds
