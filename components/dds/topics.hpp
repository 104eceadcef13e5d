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
// that timing mode: lockstep has KEEP_ALL profiles of its own for the loop's topics (why:
// deploy/qos/QOS.md), realtime and the status topic use kWriterProfile / kReaderProfile.
//
// TopicTraits<T>::within_bounds() is the IDL bound check that Writer::write() and
// Reader::take() apply. Fast DDS checks only the total serialized size against the type's
// maximum: a GeneralizedForce with 2 forces and 6 pose values (bound 3) fits in that total
// and was written and delivered as it was (checked on 2.9.1).

#include "component_status.h"
#include "drive_command.h"
#include "drive_state.h"
#include "generalized_force.h"
#include "reference.h"
#include "topic_bounds.h"

#include "config/timing_mode.hpp"
#include "dds/detail/topic_descriptor.hpp"

namespace pgpc::dds {

/// The QoS profile names (deploy/qos/profiles.xml) of one topic's writer and reader.
struct TopicProfiles {
  const char* writer;
  const char* reader;
};

/// The recorder's one reader profile, for every topic it records and in either timing mode.
inline constexpr const char* kRecorderReaderProfile = "pgpc_recorder_reader";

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
  static bool within_bounds(const ReferenceWindow& m) noexcept {
    return m.w().size() <= bounds::kMaxWindow && m.v().size() <= bounds::kMaxWindow &&
           m.pose().size() <= bounds::kMaxDof && m.velocity().size() <= bounds::kMaxDof &&
           m.acceleration().size() <= bounds::kMaxDof;
  }
  static void reserve(ReferenceWindow& m) {
    m.w().reserve(bounds::kMaxWindow);
    m.v().reserve(bounds::kMaxWindow);
    m.pose().reserve(bounds::kMaxDof);
    m.velocity().reserve(bounds::kMaxDof);
    m.acceleration().reserve(bounds::kMaxDof);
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
               : TopicProfiles{kWriterProfile, kReaderProfile};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  static bool within_bounds(const DriveState& m) noexcept {
    return m.q1().size() <= bounds::kMaxArms && m.dq1().size() <= bounds::kMaxArms &&
           m.true_pose().size() <= bounds::kMaxDof;
  }
  static void reserve(DriveState& m) {
    m.q1().reserve(bounds::kMaxArms);
    m.dq1().reserve(bounds::kMaxArms);
    m.true_pose().reserve(bounds::kMaxDof);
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
               : TopicProfiles{kWriterProfile, kReaderProfile};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  static bool within_bounds(const GeneralizedForce& m) noexcept {
    return m.u().size() <= bounds::kMaxArms && m.pose_estimate().size() <= bounds::kMaxDof &&
           m.velocity_estimate().size() <= bounds::kMaxDof;
  }
  static void reserve(GeneralizedForce& m) {
    m.u().reserve(bounds::kMaxArms);
    m.pose_estimate().reserve(bounds::kMaxDof);
    m.velocity_estimate().reserve(bounds::kMaxDof);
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
               : TopicProfiles{kWriterProfile, kReaderProfile};
  }
  static const detail::TopicDescriptor& descriptor() noexcept;
  static bool within_bounds(const DriveCommand& m) noexcept {
    return m.torque().size() <= bounds::kMaxArms && m.fm().size() <= bounds::kMaxDof;
  }
  static void reserve(DriveCommand& m) {
    m.torque().reserve(bounds::kMaxArms);
    m.fm().reserve(bounds::kMaxDof);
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
  // Strings are fixed_string<N>: bounded by construction.
  static bool within_bounds(const ComponentStatus&) noexcept { return true; }
  static void reserve(ComponentStatus&) {}
};

/// A sample whose sequences have their full bound reserved, so that Reader::take() into it
/// (and filling it before Writer::write()) never allocates. Call at configure time.
template <typename T>
T make_sample() {
  T sample;
  TopicTraits<T>::reserve(sample);
  return sample;
}

}  // namespace pgpc::dds
