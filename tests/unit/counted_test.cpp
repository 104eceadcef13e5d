#include "dds/counted.hpp"

#include <array>
#include <cstdint>

#include <gtest/gtest.h>

namespace pgpc::dds {
namespace {

// An array of 4 and its count, as a plain topic type holds them.
struct Sample {
  std::array<double, 4> values{};
  std::uint32_t count = 0;
};

TEST(Counted, AssignSetsTheValuesAndTheCount) {
  Sample s;
  const double in[] = {1.0, -2.0, 3.5};
  EXPECT_TRUE(counted(s.values, s.count).assign(in, in + 3));
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.values[0], 1.0);
  EXPECT_EQ(s.values[2], 3.5);
  EXPECT_TRUE(counted(s.values, s.count).assign(2, 7.0));
  EXPECT_EQ(s.count, 2u);
  EXPECT_EQ(s.values[1], 7.0);
  EXPECT_TRUE(counted(s.values, s.count).assign({4.0}));
  EXPECT_EQ(s.count, 1u);
}

TEST(Counted, RefusesMoreValuesThanTheArrayHoldsAndChangesNothing) {
  Sample s;
  ASSERT_TRUE(counted(s.values, s.count).assign(2, 1.0));
  const double in[] = {9.0, 9.0, 9.0, 9.0, 9.0};
  EXPECT_FALSE(counted(s.values, s.count).assign(in, in + 5));
  EXPECT_FALSE(counted(s.values, s.count).assign(5, 9.0));
  EXPECT_FALSE(counted(s.values, s.count).resize(5));
  EXPECT_EQ(s.count, 2u);
  EXPECT_EQ(s.values[0], 1.0);
  ASSERT_TRUE(counted(s.values, s.count).resize(4));
  EXPECT_FALSE(counted(s.values, s.count).push_back(9.0));
  EXPECT_EQ(s.count, 4u);
}

TEST(Counted, PushPopAndClearMoveTheCount) {
  Sample s;
  Counted v = counted(s.values, s.count);
  EXPECT_TRUE(v.empty());
  v.pop_back();  // nothing to remove
  EXPECT_EQ(s.count, 0u);
  EXPECT_TRUE(v.push_back(1.0));
  EXPECT_TRUE(v.push_back(2.0));
  EXPECT_EQ(v.size(), 2u);
  EXPECT_EQ(v[1], 2.0);
  v.pop_back();
  EXPECT_EQ(s.count, 1u);
  v.clear();
  EXPECT_EQ(s.count, 0u);
}

TEST(Counted, AViewNeverReachesPastTheArrayWhateverTheCountSays) {
  Sample s;
  s.count = 1000;  // as a malformed sample could carry it
  const Sample& c = s;
  EXPECT_EQ(counted(c.values, c.count).size(), 4u);
  EXPECT_EQ(counted(s.values, s.count).size(), 4u);
  const ConstCounted read_only = counted(s.values, s.count);
  EXPECT_EQ(read_only.end() - read_only.begin(), 4);
}

TEST(Counted, IteratesOverTheCountedValuesOnly) {
  Sample s;
  ASSERT_TRUE(counted(s.values, s.count).assign({1.0, 2.0, 3.0}));
  s.values[3] = 100.0;  // beyond the count: not seen
  double sum = 0.0;
  for (const double x : counted(static_cast<const Sample&>(s).values, s.count)) sum += x;
  EXPECT_EQ(sum, 6.0);
  for (double& x : counted(s.values, s.count)) x = 0.0;
  EXPECT_EQ(s.values[2], 0.0);
  EXPECT_EQ(s.values[3], 100.0);
}

}  // namespace
}  // namespace pgpc::dds
