#include "server/session/rate_control.hpp"

#include <gtest/gtest.h>

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;
using clock = rate_control::clock;

// Updates every 50 ms for `d` with the given estimates.
void feed(rate_control& r, clock::time_point& now, clock::duration d, double srtt, double min_rtt,
          double rate) {
  for (const auto end = now + d; now < end; now += 50ms) r.update(srtt, min_rtt, rate, now);
}

TEST(RateControl, StartsAtTheMostTheViewNeeds) {
  rate_control r(4000);
  EXPECT_EQ(r.bitrate_kbps(), 4000);
}

TEST(RateControl, BacksOffBelowTheDeliveryRateWhenAQueueBuildsUp) {
  rate_control r(4000);
  auto now = clock::now();
  // 100 ms of link, 250 ms measured: frames wait; 2 Mbit/s gets through.
  feed(r, now, 1s, 0.25, 0.1, 250000);
  EXPECT_LE(r.bitrate_kbps(), 1700);
  EXPECT_GE(r.bitrate_kbps(), 300);
}

TEST(RateControl, ProbesBackUpWhenTheRoundTripHoldsAndStaysUnderTheMaximum) {
  rate_control r(4000);
  auto now = clock::now();
  feed(r, now, 1s, 0.25, 0.1, 100000);
  const int low = r.bitrate_kbps();
  feed(r, now, 10s, 0.1, 0.1, 100000);
  EXPECT_GT(r.bitrate_kbps(), low);
  EXPECT_EQ(r.bitrate_kbps(), 4000);
}

TEST(RateControl, NeverBelowTheFloorAndFollowsANewMaximum) {
  rate_control r(4000);
  auto now = clock::now();
  feed(r, now, 5s, 1.0, 0.1, 0);
  EXPECT_EQ(r.bitrate_kbps(), 300);
  r.set_max(1000);
  feed(r, now, 20s, 0.1, 0.1, 0);
  EXPECT_EQ(r.bitrate_kbps(), 1000);
}

TEST(RateControl, NothingChangesBeforeTheLinkIsMeasured) {
  rate_control r(4000);
  auto now = clock::now();
  feed(r, now, 2s, 0, 0, 0);
  EXPECT_EQ(r.bitrate_kbps(), 4000);
}

}  // namespace
}  // namespace roomcast::server
