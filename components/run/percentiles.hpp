#pragma once
// Nearest-rank percentiles of step times and latencies: the offline loop's timing.json and
// every component's stats file report p50 / p90 / p99 / p99.9 / max the same way.

#include <vector>

namespace pgpc {

/// The value at rank round(q (n - 1)) of the sorted values (q in [0, 1]); 0 when empty.
double percentile(std::vector<double> values, double q);

/// p50 / p90 / p99 / p99.9 / max of a set of values (nearest rank); zeros when empty. The
/// loop benchmark (tests/benchmark/loop_floor.py) reads the tail ranks of the loop latency.
struct Percentiles {
  double p50 = 0.0, p90 = 0.0, p99 = 0.0, p999 = 0.0, max = 0.0;
};
Percentiles percentiles(std::vector<double> values);

}  // namespace pgpc
