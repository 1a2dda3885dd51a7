#include "server/stream/render_load.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;
using clock = render_load::clock;

constexpr double period = 1.0 / 60;

// Frames one after another for `length`, each taking `took` at full size
// and `took_half` at half; whether the last was to be rendered at half.
struct run {
  render_load load;
  clock::time_point now = clock::now();
  bool frames(clock::duration length, clock::duration took, clock::duration took_half) {
    for (const auto end = now + length; now < end;) {
      const bool half = load.half_size();
      now += half ? took_half : took;
      load.rendered(std::chrono::duration<double>(half ? took_half : took).count(), half, period, now);
    }
    return load.half_size();
  }
};

TEST(RenderLoad, FramesThatKeepUpStayFullSize) {
  run r;
  EXPECT_FALSE(r.frames(20s, 20ms, 7ms)) << "20 ms is 1.2 periods of 60 fps: late, but not by half";
}

TEST(RenderLoad, FramesTooSlowForTheViewsRateHalveOnceTheHoldIsOver) {
  run r;
  EXPECT_FALSE(r.frames(1900ms, 40ms, 13ms)) << "not before the first hold";
  EXPECT_TRUE(r.frames(200ms, 40ms, 13ms));
  // At half they still take 0.8 periods: where a full frame would not fit.
  EXPECT_TRUE(r.frames(20s, 40ms, 13ms));
}

TEST(RenderLoad, FullSizeComesBackOnceHalfSizeFramesAreQuick) {
  run r;
  ASSERT_TRUE(r.frames(3s, 40ms, 13ms));
  EXPECT_TRUE(r.frames(800ms, 40ms, 5ms)) << "not within the hold of the change";
  EXPECT_FALSE(r.frames(2s, 40ms, 5ms));
  EXPECT_FALSE(r.frames(20s, 12ms, 4ms));
}

TEST(RenderLoad, AReturnToFullSizeThatProvesTooSlowWaitsLongerBeforeTheNext) {
  run r;
  // Halved 2 s after the first frame (at about 2.04 s).
  ASSERT_TRUE(r.frames(3s, 40ms, 13ms));
  // The load lifts: full size 2 s later (4.04 s), too slow again at once.
  ASSERT_FALSE(r.frames(1500ms, 40ms, 4ms));
  ASSERT_FALSE(r.frames(1s, 40ms, 4ms)) << "changes stay 2 s apart";
  ASSERT_TRUE(r.frames(1s, 40ms, 4ms)) << "halved again at 6.04 s";
  // That bounce doubles the hold: 4 s at half, then 4 s at full.
  EXPECT_TRUE(r.frames(3s, 40ms, 4ms));
  EXPECT_FALSE(r.frames(1s, 40ms, 4ms)) << "full size again at 10.04 s";
  EXPECT_FALSE(r.frames(3s, 40ms, 4ms));
  EXPECT_TRUE(r.frames(1s, 40ms, 4ms)) << "halved again at 14.04 s";
  // And again: 8 s.
  EXPECT_TRUE(r.frames(7s, 40ms, 4ms));
  EXPECT_FALSE(r.frames(1s, 40ms, 4ms)) << "full size again at 22.04 s";
}

TEST(RenderLoad, FramesOfTheOtherSizeAndNonsenseSayNothing) {
  render_load load;
  auto now = clock::now();
  for (int i = 0; i < 200; ++i) {
    now += 40ms;
    // Half-size frames while full size is wanted (the link halved them), NaN, a negative time.
    load.rendered(0.04, true, period, now);
    load.rendered(std::nan(""), false, period, now);
    load.rendered(-1.0, false, period, now);
    load.rendered(0.04, false, 0.0, now);
  }
  EXPECT_FALSE(load.half_size());
}

}  // namespace
}  // namespace roomcast::server
