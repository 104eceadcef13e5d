// The controller's ReferenceRing and the recorder's SampleTable on their own (issue 11): no
// DDS traffic, only the generated message types.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "dds/topics.hpp"
#include "reference_ring.hpp"
#include "sample_table.hpp"

namespace pgpc {
namespace {

ReferenceWindow window(std::uint64_t k, int dof = 3, int horizon = 2, double value = 0.0) {
  ReferenceWindow m = dds::make_sample<ReferenceWindow>();
  m.sample(k);
  m.dof(static_cast<std::uint32_t>(dof));
  m.horizon(static_cast<std::uint32_t>(horizon));
  dds::w(m).assign(static_cast<std::size_t>(dof * horizon), value);
  dds::v(m).assign(static_cast<std::size_t>(dof * horizon), 0.5 * value);
  dds::pose(m).assign(static_cast<std::size_t>(dof), value);
  return m;
}

TEST(ReferenceRing, StoresAndFindsWindowsBySampleWithinItsSlots) {
  ReferenceRing ring(3, 2);
  EXPECT_EQ(ring.put(window(5, 3, 2, 1.5), 5), ReferenceRing::Put::kStored);
  const ReferenceRing::Window* w = ring.find(5);
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->w(0), 1.5);
  EXPECT_EQ(w->v(0), 0.75);
  EXPECT_EQ(ring.find(6), nullptr);
  // A window kSlots later takes the same slot: the old one is gone, not returned for it.
  EXPECT_EQ(ring.put(window(5 + ReferenceRing::kSlots, 3, 2, 2.0), 5 + ReferenceRing::kSlots),
            ReferenceRing::Put::kStored);
  EXPECT_EQ(ring.find(5), nullptr);
}

TEST(ReferenceRing, RefusesWrongSizesNonFiniteValuesStaleAndFarAheadWindows) {
  ReferenceRing ring(3, 2);
  EXPECT_EQ(ring.put(window(1, 2, 2), 0), ReferenceRing::Put::kBadSize);  // wrong dof
  EXPECT_EQ(ring.put(window(1, 3, 3), 0), ReferenceRing::Put::kBadSize);  // wrong horizon
  ReferenceWindow short_w = window(1);
  dds::w(short_w).pop_back();
  EXPECT_EQ(ring.put(short_w, 0), ReferenceRing::Put::kBadSize);
  ReferenceWindow nan_v = window(1);
  dds::v(nan_v)[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ring.put(nan_v, 0), ReferenceRing::Put::kNonFinite);
  EXPECT_EQ(ring.put(window(3), 4), ReferenceRing::Put::kStale);
  EXPECT_EQ(ring.put(window(4 + ReferenceRing::kSlots), 4), ReferenceRing::Put::kTooFarAhead);
  EXPECT_EQ(ring.find(1), nullptr);  // nothing refused was kept
}

// --- SampleTable --------------------------------------------------------------------------

DriveState state(std::uint64_t k) {
  DriveState m = dds::make_sample<DriveState>();
  m.sample(k);
  dds::true_pose(m).assign({1e-6 * static_cast<double>(k), 0.0, 0.0});
  return m;
}
GeneralizedForce force(std::uint64_t k) {
  GeneralizedForce m = dds::make_sample<GeneralizedForce>();
  m.sample(k);
  dds::pose_estimate(m).assign({0.0, 0.0, 0.0});
  m.sqrt_j(0.5);
  return m;
}
DriveCommand command(std::uint64_t k, double tau) {
  DriveCommand m = dds::make_sample<DriveCommand>();
  m.sample(k);
  dds::torque(m).assign({tau, -tau, tau, -tau});
  dds::fm(m).assign({0.0, 0.0, 0.0});
  return m;
}
void full_sample(SampleTable& t, std::uint64_t k, double tau) {
  t.put(window(k, 3, 2));
  t.put(state(k));
  t.put(force(k));
  t.put(command(k, tau));
}

TEST(SampleTable, CompleteRowsSettleInOrderAndAreWrittenOnce) {
  SampleTable t(3, 4, 10);
  full_sample(t, 0, 1.0);
  full_sample(t, 2, 3.0);  // row 1 is not complete yet: row 2 waits for it
  EXPECT_EQ(t.settled(100), 1u);
  RunLog log;
  std::uint64_t incomplete = 0;
  t.take_rows(t.settled(100), 0.01, log, incomplete);
  ASSERT_EQ(log.rows().size(), 1u);
  full_sample(t, 1, 2.0);
  EXPECT_EQ(t.settled(100), 3u);
  t.take_rows(t.settled(100), 0.01, log, incomplete);
  ASSERT_EQ(log.rows().size(), 3u);
  EXPECT_EQ(incomplete, 0u);
  EXPECT_EQ(log.rows()[2].torque(0), 3.0);
  EXPECT_DOUBLE_EQ(log.rows()[2].t, 0.02);
  // A part for a written row is ignored and counted.
  const std::uint64_t ignored = t.ignored();
  t.put(command(1, 9.0));
  EXPECT_EQ(t.ignored(), ignored + 1);
  EXPECT_EQ(t.written(), 3u);
}

TEST(SampleTable, AMissingPartSettlesOnceThePlantIsLagSamplesPastIt) {
  SampleTable t(3, 4, 20);
  full_sample(t, 0, 1.0);
  t.put(window(1, 3, 2));
  t.put(state(1));
  t.put(force(1));  // the command of sample 1 never comes
  for (std::uint64_t k = 2; k < 5; ++k) full_sample(t, k, 2.0);
  EXPECT_EQ(t.settled(5), 1u);  // the plant is at 5: not yet 5 samples past row 1
  for (std::uint64_t k = 5; k < 7; ++k) full_sample(t, k, 2.0);
  EXPECT_EQ(t.settled(5), 7u);
  RunLog log;
  std::uint64_t incomplete = 0;
  t.take_rows(7, 0.01, log, incomplete);
  EXPECT_EQ(incomplete, 1u);
  EXPECT_EQ(log.rows()[1].allocation_status, "missing");
  EXPECT_EQ(log.rows()[1].torque(0), 1.0);  // the torque the plant held: the row before's
  EXPECT_TRUE(std::isnan(log.rows()[1].FM(0)));
}

TEST(SampleTable, ALostStateIsARowMarkedMissingNotTheEndOfTheRun) {
  SampleTable t(3, 4, 3000);
  for (std::uint64_t k = 0; k < 2000; ++k) {
    if (k == 1500) continue;  // all of sample 1500 lost, within the last second at 1 ms
    full_sample(t, k, 1.0);
  }
  EXPECT_EQ(t.states(), 1500u);
  EXPECT_EQ(t.heard(), 2000u);
  EXPECT_FALSE(t.complete(t.heard()));
  RunLog log;
  std::uint64_t incomplete = 0;
  t.take_rows(t.settled(1000), 0.001, log, incomplete);  // as the recorder streams at 1 ms
  EXPECT_EQ(log.rows().size(), 1500u);                   // the gap is not a second old yet
  t.take_rows(std::max(t.heard(), t.written()), 0.001, log, incomplete);  // and at the end
  ASSERT_EQ(log.rows().size(), 2000u);
  EXPECT_EQ(incomplete, 1u);
  EXPECT_EQ(log.rows()[1500].allocation_status, "missing");
}

TEST(SampleTable, MessagesBeyondTheRunOrOfTheWrongSizeOrTwiceAreIgnoredAndCounted) {
  SampleTable t(3, 4, 5);
  t.put(state(7));  // beyond K
  DriveCommand wrong = command(0, 1.0);
  dds::torque(wrong).pop_back();  // 3 torques for 4 drives
  t.put(wrong);
  t.put(state(0));
  t.put(state(0));  // twice
  EXPECT_EQ(t.ignored(), 3u);
  t.put(window(5, 3, 2));  // the window after the last sample: no row, not counted
  EXPECT_EQ(t.ignored(), 3u);
}

}  // namespace
}  // namespace pgpc
