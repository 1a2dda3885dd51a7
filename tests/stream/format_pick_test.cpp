#include "server/stream/format_pick.hpp"

#include <gtest/gtest.h>

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;
using clock = format_pick::clock;

// 1280x720 at 60 fps: JPEG needs about 2.7 MB/s.
const double jpeg_720p = jpeg_bytes_per_second(1280, 720, 60);
constexpr double period = 1.0 / 60;

// Loopback: 1 ms, and JPEG's frames cross at 20 MB/s.
format_inputs loopback_busy() {
  return {0.001, 20e6, jpeg_720p, 0.025, period};
}
format_inputs loopback_idle() {
  return {0.001, 20e6, jpeg_720p, 0.012, period};
}
format_inputs remote(double rtt) {
  return {rtt, 20e6, jpeg_720p, 0.025, period};
}

// Feeds the same figures every 100 ms for `d`; the format at the end.
frame_format feed(format_pick& p, clock::time_point& now, const format_inputs& in, clock::duration d) {
  for (const auto end = now + d; now < end; now += 100ms) p.update(in, now);
  return p.format();
}

TEST(FormatPick, StartsWithVideoAndKeepsItUntilTheLinkIsMeasured) {
  format_pick p;
  auto now = clock::now();
  EXPECT_EQ(p.format(), frame_format::h264);
  EXPECT_EQ(feed(p, now, {0, 0, jpeg_720p, 0.05, period}, 10s), frame_format::h264);
  EXPECT_NE(p.why().find("measured"), std::string::npos);
}

TEST(FormatPick, ARemoteLinkKeepsVideoWhateverTheLoad) {
  format_pick p;
  auto now = clock::now();
  EXPECT_EQ(feed(p, now, remote(0.050), 10s), frame_format::h264);
  EXPECT_NE(p.why().find("remote"), std::string::npos);
  EXPECT_NE(p.why().find("50 ms"), std::string::npos);
}

TEST(FormatPick, ANearLinkTooSlowForJpegGetsATryThenVideoForHalfAMinute) {
  format_pick p;
  auto now = clock::now();
  const format_inputs slow{0.001, 0.5 * jpeg_720p, jpeg_720p, 0.025, period};
  // The video frames cannot tell: JPEG is tried, and its frames cross too slowly.
  EXPECT_EQ(feed(p, now, slow, 3500ms), frame_format::jpeg);
  EXPECT_EQ(feed(p, now, slow, 1500ms), frame_format::h264);
  EXPECT_NE(p.why().find("could not carry"), std::string::npos);
  EXPECT_EQ(feed(p, now, loopback_busy(), 25s), frame_format::h264);
  EXPECT_EQ(feed(p, now, loopback_busy(), 10s), frame_format::jpeg);
}

TEST(FormatPick, ANearFastLinkKeepsVideoWhileTheWorkersKeepUp) {
  format_pick p;
  auto now = clock::now();
  EXPECT_EQ(feed(p, now, loopback_idle(), 10s), frame_format::h264);
  EXPECT_NE(p.why().find("keep up"), std::string::npos);
}

TEST(FormatPick, ANearFastLinkWithBusyWorkersGoesToJpegAfterSomeSeconds) {
  format_pick p;
  auto now = clock::now();
  EXPECT_EQ(feed(p, now, loopback_busy(), 2s), frame_format::h264);
  EXPECT_NE(p.why().find("soon"), std::string::npos);
  EXPECT_EQ(feed(p, now, loopback_busy(), 1500ms), frame_format::jpeg);
  EXPECT_EQ(p.why().rfind("JPEG", 0), 0u);
  // JPEG takes the load off: the workers keep up now, and JPEG stays.
  EXPECT_EQ(feed(p, now, loopback_idle(), 10s), frame_format::jpeg);
}

TEST(FormatPick, AReasonThatComesAndGoesDoesNotSwitch) {
  format_pick p;
  auto now = clock::now();
  for (int i = 0; i < 10; ++i) {
    feed(p, now, loopback_busy(), 2s);
    feed(p, now, loopback_idle(), 200ms);
  }
  EXPECT_EQ(p.format(), frame_format::h264);
}

TEST(FormatPick, JpegGoesBackToVideoWhenTheLinkTurnsRemoteOrSlow) {
  for (const format_inputs worse :
       {remote(0.030), format_inputs{0.002, 0.5 * jpeg_720p, jpeg_720p, 0.01, period}}) {
    format_pick p;
    auto now = clock::now();
    ASSERT_EQ(feed(p, now, loopback_busy(), 4s), frame_format::jpeg);
    EXPECT_EQ(feed(p, now, worse, 500ms), frame_format::jpeg);
    EXPECT_EQ(feed(p, now, worse, 1s), frame_format::h264);
    EXPECT_EQ(p.why().rfind("video", 0), 0u);
  }
}

TEST(FormatPick, BetweenNearAndRemoteTheFormatStays) {
  // 7 ms: not near enough to go to JPEG, not far enough to leave it.
  format_pick p;
  auto now = clock::now();
  EXPECT_EQ(feed(p, now, remote(0.007), 10s), frame_format::h264);
  ASSERT_EQ(feed(p, now, loopback_busy(), 4s), frame_format::jpeg);
  EXPECT_EQ(feed(p, now, remote(0.007), 10s), frame_format::jpeg);
}

TEST(FormatPick, JpegNeedGrowsWithPixelsAndFrameRate) {
  EXPECT_NEAR(jpeg_bytes_per_second(1280, 720, 60), 2.7e6, 1e3);
  EXPECT_NEAR(jpeg_bytes_per_second(640, 360, 30), 2.7e6 / 8, 1e3);
}

}  // namespace
}  // namespace roomcast::server
