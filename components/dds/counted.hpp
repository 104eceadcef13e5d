#pragma once
// The used part of a topic's fixed array: the plain topic types (idl/topic_bounds.idl) carry
// `double q1[kMaxArms]` plus `unsigned long q1_count` where they had bounded sequences. A view
// pairs the two, so the users never index the raw array nor forget the count:
//
//   dds::counted(state.q1(), state.q1_count()).assign(q1);      // writer side: values + count
//   const auto q1 = dds::counted(state.q1(), state.q1_count());  // reader side: q1.size(), q1[i]
//
// A view never reaches past the array, whatever the count says: size() is the count clamped
// to the array's length (a count beyond it is refused earlier, by Writer::write and
// Reader::take; see topics.hpp). Header-only, no DDS include, allocation-free.

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

namespace pgpc::dds {

/// Read-only view of `size` values (the counted part of an array).
class ConstCounted {
 public:
  constexpr ConstCounted(const double* values, std::size_t size) noexcept
      : values_(values), size_(size) {}
  constexpr const double* data() const noexcept { return values_; }
  constexpr std::size_t size() const noexcept { return size_; }
  constexpr bool empty() const noexcept { return size_ == 0; }
  constexpr const double& operator[](std::size_t i) const noexcept { return values_[i]; }
  constexpr const double* begin() const noexcept { return values_; }
  constexpr const double* end() const noexcept { return values_ + size_; }

 private:
  const double* values_;
  std::size_t size_;
};

/// Writable view of an array and its count: resize() and assign() set the count.
class Counted {
 public:
  constexpr Counted(double* values, std::uint32_t& count, std::size_t capacity) noexcept
      : values_(values), count_(&count), capacity_(capacity) {}
  constexpr Counted(const Counted&) noexcept = default;
  /// No assignment: `dds::torque(a) = dds::torque(b)` would rebind a view, not copy values;
  /// use assign().
  Counted& operator=(const Counted&) = delete;
  constexpr std::size_t capacity() const noexcept { return capacity_; }
  constexpr std::size_t size() const noexcept { return *count_ < capacity_ ? *count_ : capacity_; }
  constexpr bool empty() const noexcept { return size() == 0; }
  constexpr double* data() const noexcept { return values_; }
  constexpr double& operator[](std::size_t i) const noexcept { return values_[i]; }
  constexpr double* begin() const noexcept { return values_; }
  constexpr double* end() const noexcept { return values_ + size(); }
  constexpr operator ConstCounted() const noexcept { return {values_, size()}; }

  /// Sets the count to n (the values keep what they hold); false, and nothing changed, when n
  /// exceeds the array.
  constexpr bool resize(std::size_t n) noexcept {
    if (n > capacity_) return false;
    *count_ = static_cast<std::uint32_t>(n);
    return true;
  }
  /// The values [first, last) and their count (as std::vector::assign); false, and nothing
  /// changed, when they exceed the array.
  constexpr bool assign(const double* first, const double* last) noexcept {
    if (last < first || !resize(static_cast<std::size_t>(last - first))) return false;
    for (std::size_t i = 0; first != last; ++i, ++first) values_[i] = *first;
    return true;
  }
  constexpr bool assign(std::initializer_list<double> values) noexcept {
    return assign(values.begin(), values.end());
  }
  /// n copies of `value`; false, and nothing changed, when n exceeds the array.
  constexpr bool assign(std::size_t n, double value) noexcept {
    if (!resize(n)) return false;
    for (std::size_t i = 0; i < n; ++i) values_[i] = value;
    return true;
  }
  /// One more value; false when the array is full.
  constexpr bool push_back(double value) noexcept {
    const std::size_t n = size();
    if (!resize(n + 1)) return false;
    values_[n] = value;
    return true;
  }
  /// One value fewer (none when empty).
  constexpr void pop_back() noexcept {
    if (!empty()) resize(size() - 1);
  }
  constexpr void clear() noexcept { *count_ = 0; }

 private:
  double* values_;
  std::uint32_t* count_;
  std::size_t capacity_;
};

/// The writable view of `values` with its `count` (members of one sample).
template <std::size_t N>
constexpr Counted counted(std::array<double, N>& values, std::uint32_t& count) noexcept {
  return {values.data(), count, N};
}

/// The read-only view of `values` with its `count`, clamped to N.
template <std::size_t N>
constexpr ConstCounted counted(const std::array<double, N>& values, std::uint32_t count) noexcept {
  return {values.data(), count < N ? static_cast<std::size_t>(count) : N};
}

}  // namespace pgpc::dds
