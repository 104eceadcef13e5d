// components/run/: nearest-rank percentiles and the stats file's text (<component>.json and
// gpc_offline's timing.json are written with them).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "run/percentiles.hpp"
#include "run/stats_json.hpp"

namespace pgpc {
namespace {

TEST(Percentiles, AreNearestRankAndZeroWhenEmpty) {
  const std::vector<double> v = {5.0, 1.0, 4.0, 2.0, 3.0};
  EXPECT_EQ(percentile(v, 0.0), 1.0);
  EXPECT_EQ(percentile(v, 0.5), 3.0);
  EXPECT_EQ(percentile(v, 1.0), 5.0);
  const Percentiles p = percentiles(v);
  EXPECT_EQ(p.p50, 3.0);
  EXPECT_EQ(p.p90, 5.0);
  EXPECT_EQ(p.p99, 5.0);
  EXPECT_EQ(p.p999, 5.0);
  EXPECT_EQ(p.max, 5.0);
  const Percentiles none = percentiles({});
  EXPECT_EQ(none.p50, 0.0);
  EXPECT_EQ(none.max, 0.0);
  EXPECT_EQ(percentile({}, 0.5), 0.0);
}

TEST(Percentiles, TailRanksAreNearestRankOfTheSortedValues) {
  std::vector<double> v;
  for (int i = 1001; i >= 1; --i) v.push_back(i);  // 1..1001, reversed: rank r holds r + 1
  const Percentiles p = percentiles(v);
  EXPECT_EQ(p.p50, 501.0);    // rank round(0.5 * 1000)
  EXPECT_EQ(p.p90, 901.0);    // rank 900
  EXPECT_EQ(p.p99, 991.0);    // rank 990
  EXPECT_EQ(p.p999, 1000.0);  // rank 999
  EXPECT_EQ(p.max, 1001.0);
}

TEST(StatsJson, WritesOneKeyALineInTheOrderAdded) {
  StatsJson inner;
  inner.add("after", 2.5);
  StatsJson s;
  s.add_string("name", "plant_simulator");
  s.add_json("exit_code", "0");
  s.add("loop_latency", Percentiles{10.0, 15.0, 20.0, 25.0, 30.0});
  s.add("not_finite", std::numeric_limits<double>::quiet_NaN());
  s.append(inner);
  EXPECT_EQ(s.text(),
            "{\n"
            "  \"name\": \"plant_simulator\",\n"
            "  \"exit_code\": 0,\n"
            "  \"loop_latency\": {\"p50_us\": 10, \"p90_us\": 15, \"p99_us\": 20, \"p99_9_us\": "
            "25, \"max_us\": 30},\n"
            "  \"not_finite\": null,\n"
            "  \"after\": 2.5\n"
            "}\n");
}

}  // namespace
}  // namespace pgpc
