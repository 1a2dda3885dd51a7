#include "server/session/rate_control.hpp"

#include <gtest/gtest.h>

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;
using clock = rate_control::clock;

// A controller for a 4 Mbit/s view and the time it has reached.
struct controlled {
  rate_control r{4000};
  clock::time_point now = clock::now();

  // Updates every 50 ms for `d` with the given estimates.
  void feed(clock::duration d, double srtt, double min_rtt, double rate) {
    for (const auto end = now + d; now < end; now += 50ms) r.update(srtt, min_rtt, rate, now);
  }
};

TEST(RateControl, StartsAtTheMostTheViewNeeds) {
  controlled c;
  EXPECT_EQ(c.r.bitrate_kbps(), 4000);
}

TEST(RateControl, BacksOffBelowTheDeliveryRateWhenAQueueBuildsUp) {
  controlled c;
  // 100 ms of link, 250 ms measured: frames wait; 2 Mbit/s gets through.
  c.feed(1s, 0.25, 0.1, 250000);
  EXPECT_LE(c.r.bitrate_kbps(), 1700);
  EXPECT_GE(c.r.bitrate_kbps(), 300);
}

TEST(RateControl, ProbesBackUpWhenTheRoundTripHoldsAndStaysUnderTheMaximum) {
  controlled c;
  c.feed(1s, 0.25, 0.1, 100000);
  const int low = c.r.bitrate_kbps();
  c.feed(10s, 0.1, 0.1, 100000);
  EXPECT_GT(c.r.bitrate_kbps(), low);
  EXPECT_EQ(c.r.bitrate_kbps(), 4000);
}

TEST(RateControl, NeverBelowTheFloorAndFollowsANewMaximum) {
  controlled c;
  c.feed(5s, 1.0, 0.1, 0);
  EXPECT_EQ(c.r.bitrate_kbps(), 300);
  c.r.set_max(1000);
  c.feed(20s, 0.1, 0.1, 0);
  EXPECT_EQ(c.r.bitrate_kbps(), 1000);
}

TEST(RateControl, NothingChangesBeforeTheLinkIsMeasured) {
  controlled c;
  c.feed(2s, 0, 0, 0);
  EXPECT_EQ(c.r.bitrate_kbps(), 4000);
}

}  // namespace
}  // namespace roomcast::server
