#include "sample_table.hpp"

#include <algorithm>
#include <limits>

#include "control/drive_allocation.hpp"
#include "control/path_controller.hpp"
#include "dds/node_message.hpp"

namespace pgpc {
namespace {

constexpr auto kLastAllocationStatus = static_cast<std::uint32_t>(AllocationStatus::kNonFinite);

Eigen::VectorXd not_a_number(int size) {
  return Eigen::VectorXd::Constant(size, std::numeric_limits<double>::quiet_NaN());
}

const char* controller_status_text(std::uint32_t v) {
  return v <= static_cast<std::uint32_t>(kLastControllerStatus)
             ? to_string(static_cast<ControllerStatus>(v))
             : "unknown";
}

const char* allocation_status_text(std::uint32_t v) {
  if (v == kAllocationSkipped) return to_string(AllocationStatus::kSkipped);
  return v <= kLastAllocationStatus ? to_string(static_cast<AllocationStatus>(v)) : "unknown";
}

}  // namespace

SampleTable::SampleTable(int n, int m, std::uint64_t K)
    : n_(n), m_(m), entries_(static_cast<std::size_t>(K)), held_(Eigen::VectorXd::Zero(m)) {}

SampleTable::Entry* SampleTable::entry(std::uint64_t k) {
  if (k >= entries_.size() || k < written_) return nullptr;  // beyond K, or its row is written
  return &entries_[static_cast<std::size_t>(k)];
}

void SampleTable::put(const ReferenceWindow& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry* e = entry(message.sample());
  if (e == nullptr || e->has_reference ||
      dds::pose(message).size() != static_cast<std::size_t>(n_)) {
    // Window K (after the last sample) is published but belongs to no row.
    if (message.sample() != entries_.size()) ++ignored_;
    return;
  }
  e->reference = node::as_vector(dds::pose(message));
  e->has_reference = true;
}

void SampleTable::put(const DriveState& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry* e = entry(message.sample());
  if (e == nullptr || e->has_state ||
      (!dds::true_pose(message).empty() &&
       dds::true_pose(message).size() != static_cast<std::size_t>(n_))) {
    ++ignored_;
    return;
  }
  e->true_pose = node::as_vector(dds::true_pose(message));
  e->has_state = true;
  newest_state_ = std::max(newest_state_, message.sample() + 1);
}

void SampleTable::put(const GeneralizedForce& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry* e = entry(message.sample());
  if (e == nullptr || e->has_force) {
    ++ignored_;
    return;
  }
  e->estimate = node::as_vector(dds::pose_estimate(message));
  e->sqrt_j = message.sqrt_j();
  e->controller_status = message.solver_status();
  e->has_force = true;
}

void SampleTable::put(const DriveCommand& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry* e = entry(message.sample());
  if (e == nullptr || e->has_command ||
      dds::torque(message).size() != static_cast<std::size_t>(m_)) {
    ++ignored_;
    return;
  }
  e->torque = node::as_vector(dds::torque(message));
  e->fm = node::as_vector(dds::fm(message));
  e->allocation_status = message.allocation_status();
  e->lost_sign = message.lost_sign();
  e->has_command = true;
}

std::uint64_t SampleTable::states() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::uint64_t count = 0;
  while (count < entries_.size() && entries_[count].has_state) ++count;
  return count;
}

std::uint64_t SampleTable::heard() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return newest_state_;
}

bool SampleTable::complete(std::uint64_t count) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::uint64_t k = 0; k < count && k < entries_.size(); ++k) {
    const Entry& e = entries_[k];
    if (!e.has_reference || !e.has_state || !e.has_force || !e.has_command) return false;
  }
  return true;
}

SampleTable::Progress SampleTable::progress() {
  std::lock_guard<std::mutex> lock(mutex_);
  while (progress_.samples < entries_.size()) {
    const Entry& e = entries_[progress_.samples];
    if (!e.has_reference || !e.has_state) break;
    if (e.true_pose.size() >= 2) {
      const double error = (e.true_pose.head<2>() - e.reference.head<2>()).norm();
      progress_.max_error_m = std::max(progress_.max_error_m, error);
    }
    ++progress_.samples;
  }
  return progress_;
}

std::uint64_t SampleTable::settled(std::uint64_t lag) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::uint64_t count = written_;
  while (count < entries_.size()) {
    const Entry& e = entries_[count];
    const bool complete = e.has_reference && e.has_state && e.has_force && e.has_command;
    if (!complete && count + lag >= newest_state_) break;
    ++count;
  }
  return count;
}

std::uint64_t SampleTable::written() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return written_;
}

void SampleTable::take_rows(std::uint64_t upto, double Ts, RunLog& log, std::uint64_t& incomplete) {
  std::lock_guard<std::mutex> lock(mutex_);
  upto = std::min<std::uint64_t>(upto, entries_.size());
  for (std::uint64_t k = written_; k < upto; ++k) {
    const Entry& e = entries_[k];
    LogRow row;
    row.k = static_cast<long long>(k);
    row.t = static_cast<double>(k) * Ts;
    row.reference = e.has_reference ? e.reference : not_a_number(n_);
    if (e.has_reference && e.has_state) row.true_pose = e.true_pose;
    if (e.has_force) {
      row.estimate = e.estimate;
      row.sqrt_J = e.sqrt_j;
      row.controller_status = controller_status_text(e.controller_status);
    } else {
      row.estimate = not_a_number(n_);
      row.sqrt_J = std::numeric_limits<double>::quiet_NaN();
      row.controller_status = "missing";
    }
    if (e.has_command) {
      row.FM = e.fm;
      row.torque = e.torque;
      row.allocation_status = allocation_status_text(e.allocation_status);
      row.lost_sign = e.lost_sign;
    } else {
      row.FM = not_a_number(n_);
      row.torque = held_;  // what the plant applies when a command misses its sample
      row.allocation_status = "missing";
    }
    held_ = row.torque;
    if (!e.has_reference || !e.has_state || !e.has_force || !e.has_command) ++incomplete;
    log.add(std::move(row));
  }
  written_ = std::max(written_, upto);
}

std::uint64_t SampleTable::ignored() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ignored_;
}

}  // namespace pgpc
