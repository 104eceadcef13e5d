#pragma once
// The controller's reference windows by sample number: ReferenceWindow k waits here until the
// DriveState k it belongs to is processed (the planner publishes it one sample ahead). Sized
// at construction; put() and find() allocate nothing.

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "dds/node_message.hpp"
#include "dds/topics.hpp"

namespace pgpc {

class ReferenceRing {
 public:
  /// Windows kept at most: the planner runs at most two samples ahead of the plant.
  static constexpr std::uint64_t kSlots = 16;

  struct Window {
    std::uint64_t sample = 0;
    bool full = false;
    Eigen::VectorXd w;     ///< w(k+1..k+N), N blocks of dof [m, m, rad]
    Eigen::VectorXd v;     ///< the planned velocities at the same samples [m/s, m/s, rad/s]
    Eigen::VectorXd pose;  ///< w(k), the reference at sample k
  };

  enum class Put { kStored, kBadSize, kNonFinite, kStale, kTooFarAhead };

  ReferenceRing(int dof, int horizon) : dof_(dof), horizon_(horizon) {
    for (Window& slot : slots_) {
      slot.w.resize(dof * horizon);
      slot.v.resize(dof * horizon);
      slot.pose.resize(dof);
    }
  }

  /// Checks `m` (dof, horizon, sizes, finite values) and keeps it if it is for a sample in
  /// [oldest, oldest + kSlots).
  Put put(const ReferenceWindow& m, std::uint64_t oldest) noexcept {
    if (m.dof() != static_cast<std::uint32_t>(dof_) ||
        m.horizon() != static_cast<std::uint32_t>(horizon_) ||
        dds::w(m).size() != static_cast<std::size_t>(dof_ * horizon_) ||
        dds::v(m).size() != static_cast<std::size_t>(dof_ * horizon_) ||
        dds::pose(m).size() != static_cast<std::size_t>(dof_)) {
      return Put::kBadSize;
    }
    if (!node::all_finite(dds::w(m)) || !node::all_finite(dds::v(m)) ||
        !node::all_finite(dds::pose(m))) {
      return Put::kNonFinite;
    }
    if (m.sample() < oldest) return Put::kStale;
    if (m.sample() >= oldest + kSlots) return Put::kTooFarAhead;
    Window& slot = slots_[m.sample() % kSlots];
    slot.sample = m.sample();
    slot.full = true;
    slot.w = node::as_vector(dds::w(m));
    slot.v = node::as_vector(dds::v(m));
    slot.pose = node::as_vector(dds::pose(m));
    return Put::kStored;
  }

  /// The window of sample k, or nullptr.
  const Window* find(std::uint64_t k) const noexcept {
    const Window& slot = slots_[k % kSlots];
    return slot.full && slot.sample == k ? &slot : nullptr;
  }

  static const char* to_string(Put put) noexcept {
    switch (put) {
      case Put::kStored:
        return "stored";
      case Put::kBadSize:
        return "wrong dof, horizon or size";
      case Put::kNonFinite:
        return "non-finite value";
      case Put::kStale:
        return "stale (older than the sample in progress)";
      case Put::kTooFarAhead:
        return "too far ahead";
    }
    return "?";
  }

 private:
  int dof_;
  int horizon_;
  std::array<Window, kSlots> slots_;
};

}  // namespace pgpc
