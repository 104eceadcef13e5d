#pragma once
// The five topics of the stack: names, QoS profile names (deploy/qos/profiles.xml), bounds.
//
// Ports (who writes -> who reads), types in idl/:
//   pgpc/reference          ReferenceWindow    trajectory_planner -> gpc_controller
//   pgpc/drive_state        DriveState         plant_simulator | hardware_bridge
//                                              -> gpc_controller, drive_allocator
//   pgpc/generalized_force  GeneralizedForce   gpc_controller -> drive_allocator
//   pgpc/drive_command      DriveCommand       drive_allocator -> plant_simulator | hardware_bridge
//   pgpc/status             ComponentStatus    every process -> launcher, recorder
//
// TopicTraits<T>::profile(timing) names the writer's and the reader's profile of a topic in
// that timing mode (why each: deploy/qos/QOS.md): lockstep has KEEP_ALL reliable writers for the
// loop's topics; realtime has BEST_EFFORT profiles of its own for drive_state,
// generalized_force and drive_command (measured faster, with fewer deadline misses), and uses
// kWriterProfile / kReaderProfile (RELIABLE, KEEP_LAST) for the reference. The status topic uses
// those in both. kWriterProfile / kReaderProfile are also an endpoint's default (Writer, Reader).
//
// TopicTraits<T>::within_bounds() is the IDL bound check that Writer::write() and
// Reader::take() apply: every count of a sample-bound type at most its array's length. The
// sample-bound types are plain (idl/topic_bounds.idl: fixed arrays with counts, integers for
// enums and booleans, no padding), so Fast DDS can lend samples from its pool and share them in
// memory on one host; a count is just an integer to Fast DDS, so only this check stops one that
// exceeds its array (the bounded sequences before had the same gap: Fast DDS checked only the
// total serialized size). kPlain marks the types whose writer loans and whose reader takes on
// loan (writer.hpp, reader.hpp); tests/integration/dds_plain_types_test.cpp checks that
// fastddsgen agrees (is_plain()) and that sizeof(T) is the CDR size.

#include "component_status.h"
#include "drive_command.h"
#include "drive_state.h"
#include "generalized_force.h"
#include "reference.h"
#include "topic_bounds.h"

#include "config/timing_mode.hpp"
#include "dds/counted.hpp"
#include "dds/detail/topic_descriptor.hpp"

namespace pgpc::dds {

/// The QoS profile names (deploy/qos/profiles.xml) of one topic's writer and reader.
struct TopicProfiles {
  const char* writer;
  const char* reader;
};

/// The recorder's reader profile for every topic it records: RELIABLE in lockstep (it gets every
/// sample: lockstep's writers wait for it), BEST_EFFORT in realtime (it matches the loop's
/// best-effort writers; what it misses is a row marked missing).
inline constexpr const char* kRecorderReaderProfile = "pgpc_recorder_reader";
inline constexpr const char* kRecorderRealtimeReaderProfile = "pgpc_recorder_realtime_reader";
constexpr const char* recorder_reader_profile(TimingMode mode) noexcept {
  return mode == TimingMode::kLockstep ? kRecorderReaderProfile : kRecorderRealtimeReaderProfile;
}

template <typename T>
struct TopicTraits;  // defined for the five topic types only

template <>
struct TopicTraits<ReferenceWindow> {
  static constexpr const char* kTopic = "pgpc/reference";
  static constexpr const char* kWriterProfile = "pgpc_reference_writer";
  static constexpr const char* kReaderProfile = "pgpc_reference_reader";
  static constexpr TopicProfiles profile(TimingMode mode) noexcept {
    return mode == TimingMode::kLockstep
               ? TopicProfiles{"pgpc_reference_lockstep_writer", "pgpc_reference_lockstep_reader"}
               : TopicProfiles{kWriterProfile, kReaderProfile};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  static constexpr bool kPlain = true;
  static bool within_bounds(const ReferenceWindow& m) noexcept {
    return m.w_count() <= bounds::kMaxWindow && m.v_count() <= bounds::kMaxWindow &&
           m.pose_count() <= bounds::kMaxDof && m.velocity_count() <= bounds::kMaxDof &&
           m.acceleration_count() <= bounds::kMaxDof;
  }
};

template <>
struct TopicTraits<DriveState> {
  static constexpr const char* kTopic = "pgpc/drive_state";
  static constexpr const char* kWriterProfile = "pgpc_drive_state_writer";
  static constexpr const char* kReaderProfile = "pgpc_drive_state_reader";
  static constexpr TopicProfiles profile(TimingMode mode) noexcept {
    return mode == TimingMode::kLockstep
               ? TopicProfiles{"pgpc_drive_state_lockstep_writer", kReaderProfile}
               : TopicProfiles{"pgpc_drive_state_realtime_writer",
                               "pgpc_drive_state_realtime_reader"};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  static constexpr bool kPlain = true;
  static bool within_bounds(const DriveState& m) noexcept {
    return m.q1_count() <= bounds::kMaxArms && m.dq1_count() <= bounds::kMaxArms &&
           m.true_pose_count() <= bounds::kMaxDof;
  }
};

template <>
struct TopicTraits<GeneralizedForce> {
  static constexpr const char* kTopic = "pgpc/generalized_force";
  static constexpr const char* kWriterProfile = "pgpc_generalized_force_writer";
  static constexpr const char* kReaderProfile = "pgpc_generalized_force_reader";
  static constexpr TopicProfiles profile(TimingMode mode) noexcept {
    return mode == TimingMode::kLockstep
               ? TopicProfiles{"pgpc_generalized_force_lockstep_writer", kReaderProfile}
               : TopicProfiles{"pgpc_generalized_force_realtime_writer",
                               "pgpc_generalized_force_realtime_reader"};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  static constexpr bool kPlain = true;
  static bool within_bounds(const GeneralizedForce& m) noexcept {
    return m.u_count() <= bounds::kMaxArms && m.pose_estimate_count() <= bounds::kMaxDof &&
           m.velocity_estimate_count() <= bounds::kMaxDof;
  }
};

template <>
struct TopicTraits<DriveCommand> {
  static constexpr const char* kTopic = "pgpc/drive_command";
  static constexpr const char* kWriterProfile = "pgpc_drive_command_writer";
  static constexpr const char* kReaderProfile = "pgpc_drive_command_reader";
  static constexpr TopicProfiles profile(TimingMode mode) noexcept {
    return mode == TimingMode::kLockstep
               ? TopicProfiles{"pgpc_drive_command_lockstep_writer", kReaderProfile}
               : TopicProfiles{"pgpc_drive_command_realtime_writer",
                               "pgpc_drive_command_realtime_reader"};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  static constexpr bool kPlain = true;
  static bool within_bounds(const DriveCommand& m) noexcept {
    return m.torque_count() <= bounds::kMaxArms && m.fm_count() <= bounds::kMaxDof;
  }
};

template <>
struct TopicTraits<ComponentStatus> {
  static constexpr const char* kTopic = "pgpc/status";
  static constexpr const char* kWriterProfile = "pgpc_status_writer";
  static constexpr const char* kReaderProfile = "pgpc_status_reader";
  /// The same in both modes: status is TRANSIENT_LOCAL, depth 1, whatever the loop's timing.
  static constexpr TopicProfiles profile(TimingMode) noexcept {
    return TopicProfiles{kWriterProfile, kReaderProfile};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  // Not plain (strings, an enum): not sample-bound, serialized as CDR.
  static constexpr bool kPlain = false;
  // Strings are fixed_string<N>: bounded by construction.
  static bool within_bounds(const ComponentStatus&) noexcept { return true; }
};

/// The counted arrays of the plain types as views (counted.hpp): dds::q1(state).size(),
/// dds::torque(command)[i], node::assign(dds::u(force), out.u). A const sample gives a read-only
/// view, clamped to the array.
#define PGPC_DDS_COUNTED_FIELD(Type, field)                                                \
  inline Counted field(Type& m) noexcept { return counted(m.field(), m.field##_count()); } \
  inline ConstCounted field(const Type& m) noexcept {                                      \
    return counted(m.field(), m.field##_count());                                          \
  }
PGPC_DDS_COUNTED_FIELD(ReferenceWindow, w)
PGPC_DDS_COUNTED_FIELD(ReferenceWindow, v)
PGPC_DDS_COUNTED_FIELD(ReferenceWindow, pose)
PGPC_DDS_COUNTED_FIELD(ReferenceWindow, velocity)
PGPC_DDS_COUNTED_FIELD(ReferenceWindow, acceleration)
PGPC_DDS_COUNTED_FIELD(DriveState, q1)
PGPC_DDS_COUNTED_FIELD(DriveState, dq1)
PGPC_DDS_COUNTED_FIELD(DriveState, true_pose)
PGPC_DDS_COUNTED_FIELD(GeneralizedForce, u)
PGPC_DDS_COUNTED_FIELD(GeneralizedForce, pose_estimate)
PGPC_DDS_COUNTED_FIELD(GeneralizedForce, velocity_estimate)
PGPC_DDS_COUNTED_FIELD(DriveCommand, torque)
PGPC_DDS_COUNTED_FIELD(DriveCommand, fm)
#undef PGPC_DDS_COUNTED_FIELD

/// A sample with every count zero. (The types are fixed-size: nothing to reserve any more; kept
/// so that a component builds its samples in one way at configure time.)
template <typename T>
T make_sample() {
  return T();
}

}  // namespace pgpc::dds
