#pragma once
// Message <-> Eigen helpers for the component loops: views of a sample's sequences as Eigen
// vectors (no copy) and fills of a sample's sequences from Eigen vectors (within the capacity
// that dds::make_sample() reserved: no allocation). All allocation-free.

#include <cmath>
#include <cstddef>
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

}  // namespace pgpc::node
