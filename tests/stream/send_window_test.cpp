#include "server/stream/send_window.hpp"

#include <gtest/gtest.h>

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;
using clock = send_window::clock;

// A window (2 at first, at most 16) over simulated links.
struct link_sim {
  send_window w{2, 16};
  clock::time_point now = clock::now();
  std::uint32_t frame = 0;

  // A link of `rtt` and `bytes_per_second`: frames of `frame_bytes` sent as
  // fast as the window allows for `duration`, each acked when it has crossed.
  void run(clock::duration rtt, double bytes_per_second, std::size_t frame_bytes, clock::duration duration) {
    struct flying {
      std::uint32_t frame;
      clock::time_point arrives;
    };
    std::deque<flying> flight;
    clock::time_point link_free = now;
    const auto serialise = std::chrono::duration_cast<clock::duration>(
        std::chrono::duration<double>(double(frame_bytes) / bytes_per_second));
    const auto end = now + duration;
    while (now < end) {
      while (!w.full()) {
        w.sent(++frame, frame_bytes, now);
        link_free = std::max(link_free, now) + serialise;
        flight.push_back({frame, link_free + rtt});
      }
      now = flight.front().arrives;
      w.acked(flight.front().frame, now);
      flight.pop_front();
    }
    for (const flying& f : flight) w.acked(f.frame, f.arrives);
  }
};

TEST(SendWindow, StartsAtItsInitialSizeAndFillsUp) {
  send_window w(2, 16);
  EXPECT_EQ(w.frames(), 2u);
  const auto t = clock::now();
  w.sent(1, 1000, t);
  EXPECT_FALSE(w.full());
  w.sent(2, 1000, t);
  EXPECT_TRUE(w.full());
  w.acked(1, t + 10ms);
  EXPECT_EQ(w.in_flight(), 1u);
}

TEST(SendWindow, GrowsToTheBandwidthDelayProductOfALongFastLink) {
  // 100 ms round trip, 10 Mbit/s, 20 kB frames: 6.25 frames in the pipe.
  link_sim sim;
  sim.run(100ms, 1.25e6, 20000, 5s);
  EXPECT_NEAR(sim.w.min_rtt_seconds(), 0.1, 0.02);
  EXPECT_NEAR(sim.w.delivery_rate_bytes_per_second(), 1.25e6, 0.25e6);
  EXPECT_GE(sim.w.frames(), 6u);
  EXPECT_LE(sim.w.frames(), 9u);
}

TEST(SendWindow, StaysSmallOnAShortLink) {
  link_sim sim;
  // A frame takes 16 ms to cross at this rate, which its round trip includes:
  // one frame in the pipe, one arriving.
  sim.run(1ms, 1.25e6, 20000, 2s);
  EXPECT_LE(sim.w.frames(), 3u);
  EXPECT_GE(sim.w.frames(), 1u);
}

TEST(SendWindow, AClientThatAcksAtOnceOrAcksUnsentFramesGetsAtMostTheMaximum) {
  send_window w(2, 8);
  auto t = clock::now();
  std::uint32_t frame = 0;
  for (int i = 0; i < 1000; ++i) {
    while (!w.full()) w.sent(++frame, 100000, t);
    // Acks every frame ever sent the moment they go out, and frames never sent.
    w.acked(frame + 1000, t);
    w.acked(frame, t);
    t += 1us;
  }
  EXPECT_LE(w.frames(), 8u);
  EXPECT_EQ(w.in_flight(), 0u);
  w.sent(++frame, 100000, t);
  w.acked(frame + 1, t);
  EXPECT_EQ(w.in_flight(), 1u);
}

TEST(SendWindow, AClientThatNeverAcksHoldsAtMostTheWindow) {
  send_window w(2, 8);
  const auto t = clock::now();
  std::uint32_t frame = 0;
  for (int i = 0; i < 100 && !w.full(); ++i) w.sent(++frame, 1000, t);
  EXPECT_EQ(w.in_flight(), 2u);
  EXPECT_TRUE(w.full());
  // Acks of frames already acked or from before are ignored.
  w.acked(0, t + 1s);
  EXPECT_EQ(w.in_flight(), 2u);
}

TEST(SendWindow, ShrinksWhenTheLinkGetsSlower) {
  link_sim sim;
  sim.run(100ms, 2.5e6, 20000, 4s);
  const std::uint32_t fast = sim.w.frames();
  sim.run(100ms, 0.3e6, 20000, 4s);
  EXPECT_LT(sim.w.frames(), fast);
  EXPECT_LE(sim.w.frames(), 4u);
}

TEST(SendWindow, AClientThatStopsAckingFallsToOneFrameAndGrowsAgainFromFreshAcks) {
  link_sim sim;
  sim.run(100ms, 1.25e6, 20000, 4s);
  ASSERT_GE(sim.w.frames(), 6u);
  // Frames go out; no ack comes back.
  const std::uint32_t first_unacked = sim.frame + 1;
  while (!sim.w.full()) sim.w.sent(++sim.frame, 20000, sim.now);
  sim.w.check_stall(sim.now + 500ms);
  EXPECT_GE(sim.w.frames(), 6u);  // not yet: a round trip is 100 ms, the timeout a second
  sim.now += 1500ms;
  sim.w.check_stall(sim.now);
  EXPECT_EQ(sim.w.frames(), 1u);
  EXPECT_TRUE(sim.w.full());
  // The late acks of the stalled frames free the window but measure nothing.
  const double rtt = sim.w.smoothed_rtt_seconds();
  sim.w.acked(first_unacked, sim.now);
  EXPECT_EQ(sim.w.frames(), 1u);
  EXPECT_EQ(sim.w.smoothed_rtt_seconds(), rtt);
  sim.w.acked(sim.frame, sim.now);
  EXPECT_EQ(sim.w.in_flight(), 0u);
  // Acked again as the link carries them, new frames open it up.
  sim.run(100ms, 1.25e6, 20000, 4s);
  EXPECT_GE(sim.w.frames(), 6u);
}

TEST(SendWindow, AcksOfFramesAlreadyAckedOrNeverSentCoverNothing) {
  send_window w(2, 8);
  const auto t = clock::now();
  w.sent(1, 1000, t);
  w.sent(2, 1000, t);
  EXPECT_TRUE(w.covers(1));
  EXPECT_TRUE(w.covers(2));
  EXPECT_FALSE(w.covers(3));
  w.acked(1, t + 10ms);
  EXPECT_FALSE(w.covers(1));
  EXPECT_FALSE(w.covers(0));
  for (int i = 0; i < 100; ++i) w.acked(1, t + 20ms);
  EXPECT_EQ(w.in_flight(), 1u);
  EXPECT_TRUE(w.covers(2));
}

// Frames sent one at a time, each acked `rtt_of(i)` after it went out, the
// next sent 1 ms after that ack.
template <class F>
void acks_every_frame(send_window& w, clock::time_point& now, std::uint32_t& frame, int frames, F rtt_of) {
  for (int i = 0; i < frames; ++i) {
    w.sent(++frame, 1000, now);
    now += rtt_of(i);
    w.acked(frame, now);
    now += 1ms;
  }
}

TEST(SendWindow, TheRecentMinimumRoundTripRisesWithAQueueButNotWithAClientSlowToAckSome) {
  send_window w(16, 16);
  auto now = clock::now();
  std::uint32_t frame = 0;
  acks_every_frame(w, now, frame, 60, [](int) { return 20ms; });
  EXPECT_NEAR(w.recent_min_rtt_seconds(), 0.020, 1e-6);
  // A client whose decoder holds one frame in three: the smoothed round
  // trip grows, the recent minimum stays at the link's.
  acks_every_frame(w, now, frame, 60, [](int i) { return i % 3 ? 20ms : 150ms; });
  EXPECT_GT(w.smoothed_rtt_seconds(), 0.05);
  EXPECT_NEAR(w.recent_min_rtt_seconds(), 0.020, 1e-6);
  // A queue delays every frame: within half a second the recent minimum says so.
  acks_every_frame(w, now, frame, 5, [](int) { return 120ms; });
  EXPECT_NEAR(w.recent_min_rtt_seconds(), 0.120, 1e-6);
  EXPECT_NEAR(w.min_rtt_seconds(), 0.020, 1e-6);
}

TEST(SendWindow, TheTimeAClientHeldAFrameIsTakenOffItsRoundTripButNotOffTheWindow) {
  send_window w(16, 16);
  auto now = clock::now();
  std::uint32_t frame = 0;
  // 20 ms of link; the client decodes for 100 ms before it acks.
  for (int i = 0; i < 60; ++i, now += 16ms) {
    w.sent(++frame, 1000, now);
    w.acked(frame, now + 120ms, 100ms);
  }
  EXPECT_NEAR(w.min_rtt_seconds(), 0.020, 1e-6);
  EXPECT_NEAR(w.smoothed_rtt_seconds(), 0.020, 1e-6);
  // A frame held is in flight until its ack.
  w.sent(++frame, 1000, now);
  EXPECT_EQ(w.in_flight(), 1u);
  // A client that says it held a frame longer than since it was sent gives
  // the shortest round trip, not a negative one.
  w.acked(frame, now + 10ms, 1h);
  EXPECT_EQ(w.in_flight(), 0u);
  EXPECT_GT(w.min_rtt_seconds(), 0.0);
}

}  // namespace
}  // namespace roomcast::server
