#pragma once
// Message <-> Eigen helpers for the component loops: views of a sample's counted arrays
// (dds/counted.hpp) as Eigen vectors (no copy) and fills of them from Eigen vectors. All
// allocation-free.

#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "dds/counted.hpp"

namespace pgpc::node {

/// The counted values seen as an Eigen vector (no copy; valid while the sample is unchanged).
inline Eigen::Map<const Eigen::VectorXd> as_vector(dds::ConstCounted v) noexcept {
  return {v.data(), static_cast<Eigen::Index>(v.size())};
}

/// Sets the count of `out` to v.size() and copies v into it. v.size() within the array's bound
/// is an invariant of the configuration (robot_config.cpp and the GPC config limit arms, DOF and
/// horizon to the IDL bounds); past it, only the bound's worth is copied.
inline void assign(dds::Counted out, const Eigen::Ref<const Eigen::VectorXd>& v) noexcept {
  const auto n = static_cast<std::size_t>(v.size());
  assert(n <= out.capacity());
  out.resize(n <= out.capacity() ? n : out.capacity());
  Eigen::Map<Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size())) =
      v.head(static_cast<Eigen::Index>(out.size()));
}

/// Every value finite.
inline bool all_finite(dds::ConstCounted v) noexcept {
  for (const double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

/// Size `size` and every value finite: the check of every inbound sequence.
inline bool valid_sequence(dds::ConstCounted v, int size) noexcept {
  return v.size() == static_cast<std::size_t>(size) && all_finite(v);
}

/// The verdict on an inbound DriveCommand, one rule for every consumer of commands (the plant
/// simulator and the hardware bridge): it is for the sample being served, and carries m finite
/// torques. Anything else is dropped and counted by the caller, never applied.
enum class CommandVerdict { kValid, kStale, kNotYetSent, kInvalid };

inline CommandVerdict check_command(std::uint64_t command_sample, dds::ConstCounted torque,
                                    std::uint64_t expected_sample, int drives) noexcept {
  if (command_sample < expected_sample) return CommandVerdict::kStale;
  if (command_sample > expected_sample) return CommandVerdict::kNotYetSent;
  return valid_sequence(torque, drives) ? CommandVerdict::kValid : CommandVerdict::kInvalid;
}

/// Drops and counts a command that is not valid for `k`; true when it is valid.
template <typename NodeT>
bool accept_command(NodeT& node, std::uint64_t j, dds::ConstCounted torque, std::uint64_t k,
                    int drives, std::uint64_t& stale, std::uint64_t& invalid) {
  using ull = unsigned long long;
  switch (check_command(j, torque, k, drives)) {
    case CommandVerdict::kValid:
      return true;
    case CommandVerdict::kStale:
      ++stale;
      node.drop("DriveCommand %llu during sample %llu: stale", static_cast<ull>(j),
                static_cast<ull>(k));
      return false;
    case CommandVerdict::kNotYetSent:
      node.drop("DriveCommand %llu during sample %llu: not yet sent", static_cast<ull>(j),
                static_cast<ull>(k));
      return false;
    case CommandVerdict::kInvalid:
      ++invalid;
      node.drop("DriveCommand %llu: torque not %d finite values", static_cast<ull>(j), drives);
      return false;
  }
  return false;
}

}  // namespace pgpc::node
