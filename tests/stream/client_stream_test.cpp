#include "server/stream/client_stream.hpp"

#include <gtest/gtest.h>

#include <deque>

#include <boost/json.hpp>

#include "server/stream/frame_header.hpp"

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;
using clock = client_stream::clock;
using step = client_stream::step;

// A rendered frame's message: a header and `bytes` of picture.
std::shared_ptr<std::vector<std::uint8_t>> message(std::size_t bytes = 1000) {
  auto m = std::make_shared<std::vector<std::uint8_t>>(frame_header_size + bytes, 0);
  write_frame_header(frame_header{}, *m);
  return m;
}

// A stream of 640x360 frames (2 un-acked at first, at most 16), on video or JPEG.
client_stream make_stream(bool video) {
  client_stream s(view_settings{}, 2, 16);
  s.start(640, 360, video, false);
  return s;
}

// The view changes, the stream renders a frame of `bytes` (rendering takes
// `took`) and it waits to be sent; what the stream planned for it.
stream_frame render_one(client_stream& s, clock::time_point now, clock::duration took = 5ms,
                        std::size_t bytes = 1000) {
  s.changed();
  EXPECT_EQ(s.next(now).next, step::render);
  stream_frame f = s.begin_frame(now, {}, false);
  EXPECT_TRUE(s.rendered(now + took, message(bytes)).ready);
  return f;
}

TEST(ClientStream, AVideoFrameThatWaitsIsNeverReplaced) {
  client_stream s = make_stream(true);
  const auto t0 = clock::now();
  render_one(s, t0);
  // The view changes again while the frame waits to be written: a video
  // frame refers to the one before, so no newer one replaces it.
  s.changed();
  EXPECT_EQ(s.next(t0 + 100ms).next, step::wait);
  ASSERT_NE(s.take_frame(t0 + 100ms), nullptr);
  s.frame_written();
  EXPECT_EQ(s.next(t0 + 100ms).next, step::render);
}

TEST(ClientStream, AJpegFrameThatWaitsIsReplacedByANewerOne) {
  client_stream s = make_stream(false);
  const auto t0 = clock::now();
  render_one(s, t0);
  s.changed();
  EXPECT_EQ(s.next(t0 + 100ms).next, step::render);
  s.begin_frame(t0 + 100ms, {}, false);
  const auto out = s.rendered(t0 + 105ms, message());
  EXPECT_TRUE(out.ready);
  EXPECT_TRUE(out.replaced);
}

TEST(ClientStream, TheSharperFrameOfAStillVideoViewIsDueAfterTheDelay) {
  client_stream s = make_stream(true);
  const auto t0 = clock::now();
  render_one(s, t0);
  ASSERT_NE(s.take_frame(t0 + 5ms), nullptr);
  s.frame_written();
  EXPECT_TRUE(s.acked(1, 0ms, t0 + 20ms).error.empty());
  // Still since t0: nothing yet, but a wake for when the refresh is due.
  const auto early = s.next(t0 + 100ms);
  EXPECT_EQ(early.next, step::wait);
  ASSERT_TRUE(early.wake);
  EXPECT_EQ(*early.wake, t0 + 300ms);
  EXPECT_EQ(s.next(t0 + 300ms).next, step::refresh);
  const stream_frame f = s.begin_frame(t0 + 300ms, {}, true);
  EXPECT_TRUE(f.keyframe);
  EXPECT_EQ(f.bitrate_kbps, 8 * default_bitrate_kbps(640, 360));
  // Once only: the refresh owes nothing.
  s.rendered(t0 + 305ms, message());
  ASSERT_NE(s.take_frame(t0 + 305ms), nullptr);
  s.frame_written();
  s.acked(2, 0ms, t0 + 320ms);
  const auto later = s.next(t0 + 2s);
  EXPECT_EQ(later.next, step::wait);
  EXPECT_FALSE(later.wake);
}

TEST(ClientStream, AStillJpegViewGetsNoRefresh) {
  client_stream s = make_stream(false);
  const auto t0 = clock::now();
  render_one(s, t0);
  ASSERT_NE(s.take_frame(t0 + 5ms), nullptr);
  s.frame_written();
  EXPECT_EQ(s.next(t0 + 1s).next, step::wait);
}

// Sends two frames, unacked: the first window (2) is full.
void fill_window(client_stream& s, clock::time_point& now) {
  for (int i = 0; i < 2; ++i, now += 20ms) {
    render_one(s, now);
    ASSERT_NE(s.take_frame(now + 5ms), nullptr);
    s.frame_written();
  }
}

TEST(ClientStream, AFullWindowBlocksTakeFrame) {
  client_stream s = make_stream(false);
  auto now = clock::now();
  fill_window(s, now);
  // The third frame waits for an ack, and nothing newer is rendered meanwhile.
  render_one(s, now);
  EXPECT_EQ(s.take_frame(now + 5ms), nullptr);
  EXPECT_EQ(s.next(now + 50ms).next, step::wait);
  s.acked(2, 0ms, now + 60ms);
  const auto sent = s.take_frame(now + 60ms);
  ASSERT_NE(sent, nullptr);
  const auto header = read_frame_header(*sent);
  ASSERT_TRUE(header);
  EXPECT_EQ(header->frame, 3u);
}

TEST(ClientStream, AJpegFrameThatWaitedForTheWindowIsDroppedOnTheAckWhenTheViewChanged) {
  client_stream s = make_stream(false);
  auto now = clock::now();
  fill_window(s, now);
  render_one(s, now);
  EXPECT_EQ(s.take_frame(now + 5ms), nullptr);
  s.changed();
  EXPECT_EQ(s.next(now + 50ms).next, step::wait);
  EXPECT_TRUE(s.acked(2, 0ms, now + 60ms).replaced);
  EXPECT_EQ(s.take_frame(now + 60ms), nullptr);
  EXPECT_EQ(s.next(now + 60ms).next, step::render);
}

TEST(ClientStream, AnAckOfAFrameNeverSentIsRefused) {
  client_stream s = make_stream(false);
  EXPECT_EQ(s.acked(1, 0ms, clock::now()).error, "ack.frame: frame 1 was not sent");
}

TEST(ClientStream, AReturnToVideoFromTheFormatPickStartsWithAKeyframe) {
  // A near link (1 ms) too slow for JPEG's bytes, with render workers slower
  // than the frame rate: the pick tries JPEG, then comes back to video.
  client_stream s = make_stream(true);
  auto now = clock::now();
  std::uint32_t sent = 0;
  bool saw_jpeg = false, back_to_video = false;
  for (int i = 0; i < 100 && !back_to_video; ++i, now += 100ms) {
    const stream_frame f = render_one(s, now, 25ms, 100);
    if (f.shown.view.format == frame_format::jpeg) saw_jpeg = true;
    if (saw_jpeg && is_video(f.shown.view)) {
      back_to_video = true;
      EXPECT_TRUE(f.keyframe);
    }
    ASSERT_NE(s.take_frame(now + 25ms), nullptr);
    s.frame_written();
    s.acked(++sent, 0ms, now + 26ms);
  }
  EXPECT_TRUE(saw_jpeg);
  EXPECT_TRUE(back_to_video);
}

TEST(ClientStream, AFormatTheClientAskedForStopsThePick) {
  client_stream s = make_stream(true);
  view_settings jpeg = s.view();
  jpeg.format = frame_format::jpeg;
  s.set_view(jpeg, true);
  auto now = clock::now();
  std::uint32_t sent = 0;
  for (int i = 0; i < 60; ++i, now += 100ms) {
    EXPECT_EQ(render_one(s, now, 25ms).shown.view.format, frame_format::jpeg);
    ASSERT_NE(s.take_frame(now + 25ms), nullptr);
    s.frame_written();
    EXPECT_EQ(s.acked(++sent, 0ms, now + 26ms).format_change, "");
  }
}

// A walker at 1280x720 on a link of `link_kbps` (2 ms each way, one frame
// after another) whose page takes `decode_time` a frame: each frame waits
// its turn at the decoder and is acked when decoded, with how long the page
// held it. The bitrate of the stream's last report after `seconds`, the
// lowest of the last half, and what the stream sent in the last half.
struct paced_run {
  int last_kbps = 0, lowest_late_kbps = 0;
  double late_sent_kbps = 0;
};
paced_run walk(clock::duration decode_time, int link_kbps, int seconds) {
  client_stream s(view_settings{}, 2, 16);
  s.start(1280, 720, true, false);
  struct arrival {
    std::uint32_t frame;
    clock::time_point at;
  };
  std::deque<arrival> on_the_way, at_the_page;
  std::deque<std::pair<arrival, clock::time_point>> acks;  // frame and when it came, when acked
  clock::time_point decoder_free{}, link_free{};
  const auto start = clock::now();
  paced_run out;
  out.lowest_late_kbps = 1 << 30;
  for (auto now = start; now < start + std::chrono::seconds(seconds); now += 1ms) {
    s.changed();  // walking: every frame is new
    if (s.next(now).next == step::render) {
      const stream_frame f = s.begin_frame(now, {}, false);
      // The encoder meets its bitrate: a 60th of a second's bits a frame.
      (void)s.rendered(now, message(std::size_t(f.bitrate_kbps) * 125 / 60));
    }
    if (auto m = s.take_frame(now)) {
      if (now - start >= std::chrono::seconds(seconds) / 2)
        out.late_sent_kbps += double(m->size()) * 8 / 1000 / (seconds / 2.0);
      const auto h = read_frame_header(*m);
      EXPECT_TRUE(h);
      s.frame_written();
      link_free = std::max(link_free, now) + std::chrono::microseconds(m->size() * 8000 / link_kbps);
      if (h) on_the_way.push_back({h->frame, link_free + 2ms});
    }
    while (!on_the_way.empty() && on_the_way.front().at <= now) {
      at_the_page.push_back(on_the_way.front());
      on_the_way.pop_front();
    }
    if (!at_the_page.empty() && now >= decoder_free) {
      decoder_free = now + decode_time;
      acks.push_back({at_the_page.front(), decoder_free});
      at_the_page.pop_front();
    }
    while (!acks.empty() && acks.front().second + 2ms <= now) {
      const auto [frame, acked_at] = acks.front();
      acks.pop_front();
      const auto held = std::chrono::duration_cast<std::chrono::milliseconds>(acked_at - frame.at);
      const std::string report = s.acked(frame.frame, held, now).report;
      if (report.empty()) continue;
      const auto kbps = boost::json::parse(report).as_object().at("bitrate_kbps").to_number<int>();
      out.last_kbps = kbps;
      if (now - start < std::chrono::seconds(seconds) / 2) continue;
      out.lowest_late_kbps = std::min(out.lowest_late_kbps, kbps);
    }
  }
  return out;
}

// BBR's app-limited samples: while the page, not the link, sets the pace
// (it holds each frame longer than the link takes to bring it), frames that
// wait for the window do not lower the bitrate.
TEST(ClientStream, APageHeldTo30FpsByItsDecoderKeepsTheBitrateOfAFastLink) {
  const paced_run run = walk(33ms, 100000, 12);
  EXPECT_GE(run.lowest_late_kbps, 3000) << "last " << run.last_kbps;
}

// The same page decoding as fast as frames come: the stream's own bitrate.
TEST(ClientStream, APageDecodingAtFullSpeedKeepsTheBitrate) {
  const paced_run run = walk(4ms, 100000, 12);
  EXPECT_GE(run.lowest_late_kbps, 3000) << "last " << run.last_kbps;
}

// A link slower than the stream still holds what the stream sends to about
// the link's rate, with the fast page and with the slow one (which takes
// half the frames, so its bitrate may be up to twice the link's).
TEST(ClientStream, ALinkSlowerThanTheStreamHoldsItToTheLinkWhateverThePageDecodes) {
  for (const auto decode : {4ms, 33ms}) {
    const paced_run run = walk(decode, 1500, 12);
    EXPECT_LE(run.late_sent_kbps, 1500 * 1.05) << decode.count() << " ms a frame; last " << run.last_kbps;
    EXPECT_GE(run.late_sent_kbps, 1500 * 0.5) << decode.count() << " ms a frame; last " << run.last_kbps;
  }
}

}  // namespace
}  // namespace roomcast::server

namespace roomcast::server {
namespace {

// A walker at 1280x720 on a fast link (acks 1 ms after a frame is sent)
// whose frames take `took` from their start to their image at full size and
// a third of it at half (the render pool's queue behind other viewers):
// what the last frame was rendered at, and the last report's "half_for".
// The view is still from `now + length` on.
struct loaded_walk {
  view_settings last{};
  std::string half_for;
};
loaded_walk walk_loaded(client_stream& s, clock::time_point& now, clock::duration length,
                        clock::duration took) {
  loaded_walk out;
  std::optional<stream_frame> rendering;
  clock::time_point done_at{};
  std::deque<std::pair<std::uint32_t, clock::time_point>> sent;
  // The walk, then 100 ms for the last frame to be rendered, sent and acked.
  const auto walk_end = now + length;
  for (const auto end = walk_end + 100ms; now < end; now += 1ms) {
    if (now < walk_end) s.changed();
    if (!rendering && s.next(now).next == step::render) {
      rendering = s.begin_frame(now, {}, false);
      done_at = now + (rendering->shown.view.width < 1280 ? took / 3 : took);
    }
    if (rendering && now >= done_at) {
      (void)s.rendered(now, message());
      out.last = rendering->shown.view;
      rendering.reset();
    }
    if (auto m = s.take_frame(now)) {
      s.frame_written();
      sent.push_back({read_frame_header(*m)->frame, now});
    }
    while (!sent.empty() && sent.front().second + 1ms <= now) {
      const std::string report = s.acked(sent.front().first, 0ms, now).report;
      sent.pop_front();
      if (report.empty()) continue;
      const auto o = boost::json::parse(report).as_object();
      out.half_for = o.contains("half_for") ? std::string(o.at("half_for").as_string()) : "";
    }
  }
  return out;
}

// render_load, through the stream: frames 2.4 periods late halve the view,
// and once half-size frames are quick, full size comes back.
TEST(ClientStream, VideoFramesTheServerCannotRenderInTimeComeAtHalfSizeUntilItCan) {
  client_stream s(view_settings{}, 2, 16);
  s.start(1280, 720, true, false);
  auto now = clock::now();
  const loaded_walk slow = walk_loaded(s, now, 4s, 40ms);
  EXPECT_EQ(slow.last.width, 640);
  EXPECT_EQ(slow.last.height, 360);
  EXPECT_EQ(slow.half_for, "load");
  const loaded_walk quick = walk_loaded(s, now, 4s, 6ms);
  EXPECT_EQ(quick.last.width, 1280);
  EXPECT_EQ(quick.half_for, "");
}

TEST(ClientStream, UnderLoadAStillViewsSharperFrameIsFullSize) {
  client_stream s(view_settings{}, 2, 16);
  s.start(1280, 720, true, false);
  auto now = clock::now();
  ASSERT_EQ(walk_loaded(s, now, 4s, 40ms).last.width, 640);
  // Nothing changes any more: the one sharper frame is due 300 ms on.
  now += 300ms;
  ASSERT_EQ(s.next(now).next, step::refresh);
  const stream_frame f = s.begin_frame(now, {}, true);
  EXPECT_EQ(f.shown.view.width, 1280);
  EXPECT_EQ(f.shown.view.height, 720);
  EXPECT_TRUE(f.keyframe);
}

TEST(ClientStream, WithoutHalfSizeUnderLoadSlowFramesKeepTheViewsSize) {
  client_stream s(view_settings{}, 2, 16, /*half_under_load=*/false);
  s.start(1280, 720, true, false);
  auto now = clock::now();
  EXPECT_EQ(walk_loaded(s, now, 4s, 40ms).last.width, 1280);
}

// A view too small to halve (under 640x360) keeps its size under load.
TEST(ClientStream, AViewTooSmallToHalveKeepsItsSizeUnderLoad) {
  client_stream s(view_settings{}, 2, 16);
  s.start(480, 270, true, false);
  auto now = clock::now();
  EXPECT_EQ(walk_loaded(s, now, 4s, 40ms).last.width, 480);
}

}  // namespace
}  // namespace roomcast::server
