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
  void feed(clock::duration d, double srtt, double min_rtt, double rate, bool window_limited = false) {
    for (const auto end = now + d; now < end; now += 50ms) r.update(srtt, min_rtt, rate, now, window_limited);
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

TEST(RateControl, FramesWaitingForTheWindowOnASlowerLinkBackOffWithoutAQueue) {
  controlled c;
  // The round trip holds (the window keeps the queue short) but 1.5 Mbit/s
  // is all the acks deliver while frames wait for the window.
  c.feed(2s, 0.15, 0.15, 187500, true);
  EXPECT_EQ(c.r.bitrate_kbps(), 4000);  // not while the window grows at the start
  c.feed(2s, 0.15, 0.15, 187500, true);
  // Then it stays near the link: backed off below it, probing a little over.
  for (int i = 0; i < 20; ++i) {
    c.feed(250ms, 0.15, 0.15, 187500, true);
    EXPECT_LE(c.r.bitrate_kbps(), 1800);
    EXPECT_GE(c.r.bitrate_kbps(), 1000);
  }
  // The same delivery without waiting frames is the picture sending little: no back-off.
  controlled still;
  still.feed(4s, 0.15, 0.15, 20000, false);
  EXPECT_EQ(still.r.bitrate_kbps(), 4000);
}

}  // namespace
}  // namespace roomcast::server
