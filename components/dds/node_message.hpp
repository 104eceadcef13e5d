#pragma once
// Message <-> Eigen helpers for the component loops: views of a sample's sequences as Eigen
// vectors (no copy) and fills of a sample's sequences from Eigen vectors (within the capacity
// that dds::make_sample() reserved: no allocation). All allocation-free.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace pgpc::node {

/// A sequence seen as an Eigen vector (no copy; valid while the sequence is unchanged).
inline Eigen::Map<const Eigen::VectorXd> as_vector(const std::vector<double>& v) noexcept {
  return {v.data(), static_cast<Eigen::Index>(v.size())};
}

/// Resizes `out` to v.size() (within its reserved capacity) and copies v into it.
inline void assign(std::vector<double>& out, const Eigen::Ref<const Eigen::VectorXd>& v) {
  out.resize(static_cast<std::size_t>(v.size()));
  Eigen::Map<Eigen::VectorXd>(out.data(), v.size()) = v;
}

/// Every value finite.
inline bool all_finite(const std::vector<double>& v) noexcept {
  for (const double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

/// Size `size` and every value finite: the check of every inbound sequence.
inline bool valid_sequence(const std::vector<double>& v, int size) noexcept {
  return v.size() == static_cast<std::size_t>(size) && all_finite(v);
}

/// The verdict on an inbound DriveCommand, one rule for every consumer of commands (the plant
/// simulator and the hardware bridge): it is for the sample being served, and carries m finite
/// torques. Anything else is dropped and counted by the caller, never applied.
enum class CommandVerdict { kValid, kStale, kNotYetSent, kInvalid };

inline CommandVerdict check_command(std::uint64_t command_sample, const std::vector<double>& torque,
                                    std::uint64_t expected_sample, int drives) noexcept {
  if (command_sample < expected_sample) return CommandVerdict::kStale;
  if (command_sample > expected_sample) return CommandVerdict::kNotYetSent;
  return valid_sequence(torque, drives) ? CommandVerdict::kValid : CommandVerdict::kInvalid;
}

/// Drops and counts a command that is not valid for `k`; true when it is valid.
template <typename NodeT>
bool accept_command(NodeT& node, std::uint64_t j, const std::vector<double>& torque,
                    std::uint64_t k, int drives, std::uint64_t& stale, std::uint64_t& invalid) {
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
