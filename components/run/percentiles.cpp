#include "run/percentiles.hpp"

#include <algorithm>
#include <cstddef>

namespace pgpc {
namespace {

double at_sorted(const std::vector<double>& sorted, double q) {
  const auto i = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(i, sorted.size() - 1)];
}

}  // namespace

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return at_sorted(values, q);
}

Percentiles percentiles(std::vector<double> values) {
  Percentiles p;
  if (values.empty()) return p;
  std::sort(values.begin(), values.end());
  p.p50 = at_sorted(values, 0.5);
  p.p90 = at_sorted(values, 0.9);
  p.p99 = at_sorted(values, 0.99);
  p.p999 = at_sorted(values, 0.999);
  p.max = values.back();
  return p;
}

}  // namespace pgpc
