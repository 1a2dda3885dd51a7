#include "server/stream/rate_control.hpp"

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
  // A queue alone (no frame waited for the window) keeps the frame rate.
  EXPECT_EQ(c.r.frame_rate_share(), 1.0);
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

// Below the floor: 150 kbit/s (18750 bytes/s) is all the link carries, and
// frames wait for the window.
constexpr double slow_link = 18750;

TEST(RateControl, AtTheFloorFramesWaitingForTheWindowLowerTheFrameRate) {
  controlled c;
  c.feed(4s, 0.15, 0.15, slow_link, true);
  // The bitrate stays at the floor; the frame rate takes the stream near the
  // link (150 of 300 kbit/s is a share of 0.5), backed off below it and
  // probing a little over.
  for (int i = 0; i < 20; ++i) {
    c.feed(250ms, 0.15, 0.15, slow_link, true);
    EXPECT_EQ(c.r.bitrate_kbps(), 300);
    EXPECT_GE(c.r.frame_rate_share(), 0.35);
    EXPECT_LE(c.r.frame_rate_share(), 0.65);
  }
}

TEST(RateControl, AQueueWhileFramesWaitForTheWindowLowersTheFrameRateToo) {
  controlled c;
  // The acks deliver what the stream sends, but the round trip grows.
  c.feed(4s, 0.6, 0.15, 37500, true);
  EXPECT_EQ(c.r.bitrate_kbps(), 300);
  EXPECT_LT(c.r.frame_rate_share(), 1.0);
}

TEST(RateControl, AStillSceneSendingLittleKeepsItsBitrateAndFrameRate) {
  controlled c;
  // A few small frames, none waiting: the acks deliver far under the floor.
  c.feed(10s, 0.15, 0.15, 500, false);
  EXPECT_EQ(c.r.bitrate_kbps(), 4000);
  EXPECT_EQ(c.r.frame_rate_share(), 1.0);
}

TEST(RateControl, TheFrameRateFallsToAnEighthAtMostAndAQueueThenHoldsIt) {
  controlled c;
  c.feed(10s, 0.15, 0.15, 0, true);
  EXPECT_EQ(c.r.bitrate_kbps(), 300);
  EXPECT_DOUBLE_EQ(c.r.frame_rate_share(), 0.125);
  // A queue without waiting frames neither lowers it further nor lifts it.
  c.feed(3s, 1.0, 0.15, 0, false);
  EXPECT_DOUBLE_EQ(c.r.frame_rate_share(), 0.125);
}

TEST(RateControl, WhenTheLinkRecoversTheFrameRateComesBackBeforeTheBitrate) {
  controlled c;
  c.feed(6s, 0.15, 0.15, slow_link, true);
  ASSERT_LT(c.r.frame_rate_share(), 1.0);
  // 8 Mbit/s and nothing waits.
  for (int i = 0; i < 400; ++i) {
    c.feed(50ms, 0.15, 0.15, 1e6, false);
    if (c.r.bitrate_kbps() > 300) {
      EXPECT_EQ(c.r.frame_rate_share(), 1.0) << "the bitrate rose while the frame rate was not full";
    }
  }
  EXPECT_EQ(c.r.bitrate_kbps(), 4000);
}

// 100 kbit/s: under half the floor.
constexpr double slower_link = 12500;

TEST(RateControl, UnderHalfTheFloorAViewThatMayHalveIsRenderedAtHalfSizeAtMoreFrames) {
  controlled c;
  c.r.allow_half_size(true);
  c.feed(6s, 0.15, 0.15, slower_link, true);
  ASSERT_TRUE(c.r.half_size());
  // Half the floor's bitrate for a quarter of the pixels; the frame rate takes
  // the stream near the link (100 of 150 kbit/s), more frames than the full
  // size at the floor's bitrate would get (a third).
  for (int i = 0; i < 20; ++i) {
    c.feed(250ms, 0.15, 0.15, slower_link, true);
    EXPECT_TRUE(c.r.half_size());
    EXPECT_EQ(c.r.bitrate_kbps(), 150);
    EXPECT_GE(c.r.frame_rate_share(), 0.45);
    EXPECT_LE(c.r.frame_rate_share(), 0.85);
  }
}

TEST(RateControl, AViewThatMayNotHalveKeepsItsSizeAndLowersTheFrameRate) {
  controlled c;
  c.feed(6s, 0.15, 0.15, slower_link, true);
  EXPECT_FALSE(c.r.half_size());
  EXPECT_EQ(c.r.bitrate_kbps(), 300);
  EXPECT_LE(c.r.frame_rate_share(), 0.45);
  // Nor once it was half size and the view became too small to halve.
  controlled d;
  d.r.allow_half_size(true);
  d.feed(6s, 0.15, 0.15, slower_link, true);
  ASSERT_TRUE(d.r.half_size());
  d.r.allow_half_size(false);
  EXPECT_FALSE(d.r.half_size());
}

TEST(RateControl, TwoThirdsOfTheFloorKeepTheSizeAndTheSizeComesBackWhenTheLinkDoes) {
  controlled c;
  c.r.allow_half_size(true);
  // 200 kbit/s: the frame rate falls to about two thirds at full size.
  for (int i = 0; i < 32; ++i) {
    c.feed(250ms, 0.15, 0.15, 25000, true);
    EXPECT_FALSE(c.r.half_size());
  }
  EXPECT_EQ(c.r.bitrate_kbps(), 300);
  EXPECT_LT(c.r.frame_rate_share(), 0.8);
  c.feed(6s, 0.15, 0.15, slower_link, true);
  ASSERT_TRUE(c.r.half_size());
  // 8 Mbit/s and nothing waits: full size again, then the full bitrate.
  int seconds_to_full_size = 0;
  while (c.r.half_size() && seconds_to_full_size < 20) {
    c.feed(1s, 0.15, 0.15, 1e6, false);
    ++seconds_to_full_size;
  }
  EXPECT_FALSE(c.r.half_size());
  EXPECT_LE(seconds_to_full_size, 6);
  c.feed(20s, 0.15, 0.15, 1e6, false);
  EXPECT_EQ(c.r.bitrate_kbps(), 4000);
}

TEST(RateControl, FromTheLowestFrameRateAtHalfSizeAFastLinkGivesFullQualityWithinTenSeconds) {
  controlled c;
  c.r.allow_half_size(true);
  c.feed(10s, 0.15, 0.15, 0, true);
  ASSERT_TRUE(c.r.half_size());
  ASSERT_LE(c.r.frame_rate_share(), 0.25);
  c.feed(1s, 0.15, 0.15, 1e6, false);  // the hold after the last back-off
  int seconds = 1;
  while (c.r.bitrate_kbps() < 4000 && seconds < 30) {
    c.feed(1s, 0.15, 0.15, 1e6, false);
    ++seconds;
  }
  EXPECT_FALSE(c.r.half_size());
  EXPECT_EQ(c.r.frame_rate_share(), 1.0);
  EXPECT_LE(seconds, 10);
}

TEST(RateControl, TheSizeChangesAtMostEveryFewSecondsOnALinkAtTheEdge) {
  controlled c;
  c.r.allow_half_size(true);
  // The link swings around half the floor every 400 ms.
  int changes = 0;
  bool was = c.r.half_size();
  for (int i = 0; i < 50; ++i) {
    c.feed(400ms, 0.15, 0.15, i % 2 ? 12500 : 37500, true);
    changes += c.r.half_size() != was;
    was = c.r.half_size();
  }
  EXPECT_LE(changes, 7) << "20 s: one change every 3 s at most";
}

}  // namespace
}  // namespace roomcast::server
