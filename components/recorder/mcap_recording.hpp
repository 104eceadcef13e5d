#pragma once
// run.mcap: every message the recorder takes of the five topics, as CDR (the generated type
// support's serialize(), with its 4-byte encapsulation header), into an MCAP file
// (components/mcap/mcap_writer.hpp) written by a thread of its own.
//
//   channels  pgpc/reference, pgpc/drive_state, pgpc/generalized_force, pgpc/drive_command,
//             pgpc/status; message encoding "cdr"
//   schemas   encoding "omgidl", name pgpc::<Type>, the type's IDL as one text with constants
//             folded (generated/mcap/topic_schemas.hpp, components/mcap/idl_schemas.py)
//   times     log_time = when the recorder took the message, publish_time = its stamp_ns,
//             both CLOCK_MONOTONIC [ns] (negative stamps as 0); metadata record "pgpc" says so
//
// The collector threads call record() (one thread per topic; each topic has its own
// serialiser): the message is serialised into that topic's preallocated buffer and copied into a
// slot of a bounded queue (preallocated; full: the message is dropped and counted, the caller
// never waits on the file). finish() drains the queue and completes the file: run.mcap.part is
// renamed run.mcap only then, so a crash leaves run.mcap.part and the streamed log.csv.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "component_status.h"
#include "drive_command.h"
#include "drive_state.h"
#include "generalized_force.h"
#include "reference.h"

namespace pgpc {

class McapRecording {
 public:
  using Metadata = std::map<std::string, std::string>;

  /// Creates DIR/run.mcap.part (schemas, channels, metadata: `run` plus the time base) and
  /// starts the writer thread. Throws std::runtime_error if the file cannot be created.
  McapRecording(const std::string& out_dir, std::size_t queue_slots, const Metadata& run);
  ~McapRecording();  ///< without finish(): the thread stops, run.mcap.part stays
  McapRecording(const McapRecording&) = delete;
  McapRecording& operator=(const McapRecording&) = delete;

  /// From the topic's one collector thread: false if the message was dropped (queue full, or
  /// it could not be serialised), counted in dropped().
  bool record(const ReferenceWindow& m, std::int64_t receive_ns) noexcept;
  bool record(const DriveState& m, std::int64_t receive_ns) noexcept;
  bool record(const GeneralizedForce& m, std::int64_t receive_ns) noexcept;
  bool record(const DriveCommand& m, std::int64_t receive_ns) noexcept;
  bool record(const ComponentStatus& m, std::int64_t receive_ns) noexcept;

  /// After the collectors stopped: writes what is queued, completes the file and renames it
  /// to DIR/run.mcap. False (error() says why, run.mcap.part left) on an I/O error.
  bool finish();

  std::uint64_t queued() const noexcept;   ///< messages accepted into the queue
  std::uint64_t dropped() const noexcept;  ///< messages not recorded (queue full, serialise)
  std::uint64_t written() const noexcept;  ///< messages in the file (after finish())
  std::uint32_t chunks() const noexcept;   ///< chunks in the file (after finish())
  const std::string& error() const noexcept;
  std::string path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pgpc
