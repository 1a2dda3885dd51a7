#include <gtest/gtest.h>

#include <cstdio>
#include <deque>

#include <boost/json.hpp>

#include "tests/e2e/server_test_support.hpp"

// Clients that lie in their acks, over a real WebSocket: one that never acks,
// one that stops, one that acks frames it never got and one that acks the
// same frame again and again. Each gets a bounded window and costs the server
// no more than the one frame waiting for it.
namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::bytes_of;
using test::test_server;
using test::tiny_site;
using test::video_formats;
using test::ws_client;

// How many frames the server has rendered, from its metrics.
std::uint64_t renders(test_server& srv) {
  const std::string text = srv.get().stats().exposition();
  const std::string key = "roomcast_render_seconds_count ";
  const auto at = text.find(key);
  return at == std::string::npos ? 0 : std::stoull(text.substr(at + key.size()));
}

// What came in over `d`: the frames (their numbers) and the text messages.
struct arrivals {
  std::vector<std::uint32_t> frames;
  std::vector<json::object> texts;

  std::size_t count(std::string_view type, std::string_view code = {}) const {
    return std::size_t(std::count_if(texts.begin(), texts.end(), [&](const json::object& o) {
      return o.at("type").as_string() == type && (code.empty() || o.at("code").as_string() == code);
    }));
  }
};

const char* const turn_key = R"({"type":"keys","down":["KeyL"]})";

// Reads for `d`, acking every frame when `ack` says so, and holds the turn
// key (held keys are let go after a second without a keys message).
arrivals read_for(ws_client& c, std::chrono::milliseconds d, bool ack) {
  arrivals got;
  const auto end = std::chrono::steady_clock::now() + d;
  auto keys_at = std::chrono::steady_clock::now();
  for (auto now = keys_at; now < end; now = std::chrono::steady_clock::now()) {
    if (now >= keys_at) {
      c.send(turn_key);
      keys_at = now + 250ms;
    }
    auto m =
        c.next(std::chrono::duration_cast<std::chrono::milliseconds>(std::min(end, keys_at) - now) + 1ms);
    if (!m) continue;
    if (!m->binary) {
      got.texts.push_back(json::parse(m->data).as_object());
      continue;
    }
    auto h = read_frame_header(bytes_of(m->data));
    if (!h) continue;
    got.frames.push_back(h->frame);
    if (ack) c.ack(h->frame);
  }
  return got;
}

// Reads until `n` frames have come (a bounded wait); their numbers.
std::vector<std::uint32_t> first_frames(ws_client& c, std::size_t n) {
  std::vector<std::uint32_t> got;
  while (got.size() < n) {
    auto f = c.next_frame();
    if (!f) break;
    got.push_back(f->header.frame);
  }
  return got;
}

class LyingClients : public ::testing::Test {
 protected:
  // Joins with video at 64x48 and holds a turn key, so frames keep coming
  // to a client that acks.
  void join_turning() {
    ASSERT_TRUE(c.join(srv.editor_token(), 64, 48, "lobby", video_formats));
    // Asked for, so the server does not pick JPEG on a busy machine.
    c.send(R"({"type":"view","format":"h264"})");
    c.send(turn_key);
  }

  tiny_site site;
  // A low message rate, so a flood of acks reaches it quickly.
  test_server srv{site, [](server_options& o) { o.messages_per_second = 20; }};
  ws_client c{srv.port()};
};

TEST_F(LyingClients, OneThatNeverAcksGetsTheFirstWindowAndTheServerRendersOneMore) {
  join_turning();
  EXPECT_EQ(first_frames(c, 2), (std::vector<std::uint32_t>{1, 2}));
  // The window starts at two frames; without an ack no third is sent.
  auto got = read_for(c, 1000ms, false);
  EXPECT_TRUE(got.frames.empty());
  // One frame waits, rendered; no more are made however long the camera turns.
  const auto before = renders(srv);
  EXPECT_LE(before, 3u);
  got = read_for(c, 1000ms, false);
  EXPECT_TRUE(got.frames.empty());
  EXPECT_EQ(renders(srv), before);
  // An ack lets the waiting frame go, and the stream goes on.
  c.ack(2);
  got = read_for(c, 1000ms, true);
  ASSERT_FALSE(got.frames.empty());
  EXPECT_EQ(got.frames.front(), 3u);
}

TEST_F(LyingClients, OneThatStopsAckingFallsToAWindowOfOne) {
  join_turning();
  // Acked as they come: the window is measured (at least two: one in the pipe, one arriving).
  auto got = read_for(c, 2500ms, true);
  ASSERT_GE(got.count("stream"), 1u);
  const json::object before = got.texts.back();
  // Then no acks for a second and a half: only the window's frames come.
  got = read_for(c, 1500ms, false);
  ASSERT_FALSE(got.frames.empty());
  EXPECT_LE(got.frames.size(), 16u);
  const std::uint32_t last = got.frames.back();
  got = read_for(c, 300ms, false);
  EXPECT_TRUE(got.frames.empty());
  // The ack after the stall: the server reports a window of one.
  c.ack(last);
  std::optional<json::object> report;
  for (int i = 0; i < 200 && !report; ++i) {
    auto m = c.next();
    if (!m) break;
    if (m->binary) {
      if (auto h = read_frame_header(bytes_of(m->data))) c.ack(h->frame);
    } else if (auto o = json::parse(m->data).as_object(); o.at("type").as_string() == "stream") {
      report = o;
    }
  }
  ASSERT_TRUE(report);
  EXPECT_EQ(report->at("window").to_number<int>(), 1);
}

TEST_F(LyingClients, AcksOfFramesNeverSentAreRefusedAndAFloodOfThemIsRateLimited) {
  join_turning();
  ASSERT_EQ(first_frames(c, 2).size(), 2u);
  for (int i = 0; i < 200; ++i) c.ack(1000 + std::uint32_t(i));
  auto got = read_for(c, 1500ms, false);
  // None of them freed the window.
  EXPECT_TRUE(got.frames.empty());
  EXPECT_GE(got.count("error", "invalid_argument"), 1u);
  EXPECT_LT(got.count("error", "invalid_argument"), 200u);
  EXPECT_GE(got.count("error", "rate_limited"), 1u);
  // A true ack still goes through the exhausted rate limit and frames come again.
  c.ack(2);
  got = read_for(c, 1000ms, true);
  ASSERT_FALSE(got.frames.empty());
  EXPECT_EQ(got.frames.front(), 3u);
}

TEST_F(LyingClients, AcksOfTheSameFrameAgainAndAgainFreeNothing) {
  join_turning();
  ASSERT_EQ(first_frames(c, 2).size(), 2u);
  c.ack(1);
  // One frame freed, and the window measured: at least one more is sent.
  auto got = read_for(c, 500ms, false);
  ASSERT_FALSE(got.frames.empty());
  EXPECT_EQ(got.frames.front(), 3u);
  EXPECT_LE(got.frames.size(), 16u);
  const std::uint32_t last = got.frames.back();
  const auto limited = srv.get().stats().messages_rate_limited.load();
  for (int i = 0; i < 500; ++i) c.ack(1);
  got = read_for(c, 1500ms, false);
  EXPECT_TRUE(got.frames.empty());
  EXPECT_GT(srv.get().stats().messages_rate_limited.load(), limited);
  c.ack(last);
  got = read_for(c, 1000ms, true);
  ASSERT_FALSE(got.frames.empty());
  EXPECT_EQ(got.frames.front(), last + 1);
}

// A page held to 30 frames a second by its decoder, on loopback: it acks
// each frame once decoded, a frame every 33 ms at most (the others wait
// their turn), saying how long it held it. The client, not the link, sets
// the pace, so the bitrate stays what the view needs (about 950 kbit/s at
// 640x360) instead of falling to the floor (300) as for a slow link.
TEST(SlowDecoder, APageHeldTo30FpsByItsDecoderKeepsTheBitrateOfTheLink) {
  tiny_site site;
  test_server srv{site};
  ws_client c{srv.port()};
  ASSERT_TRUE(c.join(srv.editor_token(), 640, 360, "lobby", video_formats));
  c.send(R"({"type":"view","format":"h264"})");
  using clock = std::chrono::steady_clock;
  struct frame_in {
    std::uint32_t frame;
    clock::time_point came;
  };
  std::deque<frame_in> waiting;
  frame_in decoding{0, {}};  // frame 0: none
  clock::time_point decoded_at{};
  const auto start = clock::now();
  auto keys_at = start;
  int lowest_late = 1 << 30, reports = 0, acks = 0;
  for (auto now = start; now < start + 8s; now = clock::now()) {
    if (now >= keys_at) {
      c.send(turn_key);
      keys_at = now + 250ms;
    }
    if (decoding.frame != 0 && now >= decoded_at) {
      const auto held = std::chrono::duration_cast<std::chrono::milliseconds>(now - decoding.came).count();
      c.send(json::serialize(json::object{{"type", "ack"}, {"frame", decoding.frame}, {"held_ms", held}}));
      ++acks;
      decoding.frame = 0;
    }
    if (decoding.frame == 0 && !waiting.empty()) {
      decoding = waiting.front();
      waiting.pop_front();
      decoded_at = now + 33ms;
    }
    auto m = c.next(2ms);
    if (!m) continue;
    if (m->binary) {
      if (auto h = read_frame_header(bytes_of(m->data))) waiting.push_back({h->frame, clock::now()});
      continue;
    }
    const json::object o = json::parse(m->data).as_object();
    if (o.at("type").as_string() != "stream" || !o.contains("bitrate_kbps") || now - start < 4s) continue;
    ++reports;
    lowest_late = std::min(lowest_late, o.at("bitrate_kbps").to_number<int>());
  }
  std::printf(
      "a page decoding 30 frames a second: %d acks in 8 s, lowest bitrate of the last 4 s %d kbit/s\n", acks,
      lowest_late);
  ASSERT_GT(reports, 0) << "stream reports come once a second";
  EXPECT_GE(lowest_late, 700);
}

}  // namespace
}  // namespace roomcast::server
