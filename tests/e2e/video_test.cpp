#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <boost/json.hpp>

#include "codecs/video_codec.hpp"
#include "renderer/image_io.hpp"
#include "tests/e2e/server_test_support.hpp"

// The video stream seen by a real client: the format the hello asks for, the
// keyframes, and JPEG for a client that does not ask.
namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::bytes_of;
using test::test_server;
using test::tiny_site;
using test::video_formats;
using test::ws_client;

// Decodes one frame of the stream; the picture's size, or none when it gave none.
std::optional<std::pair<int, int>> decode(render::video_decoder& d, const ws_client::frame& f) {
  render::yuv_picture out;
  auto got = d.decode(bytes_of(f.image), out);
  if (!got || !*got) return std::nullopt;
  return std::pair{out.width, out.height};
}

// The picture a keyframe gives a decoder that saw nothing before it.
std::optional<std::pair<int, int>> decode_alone(const ws_client::frame& f) {
  auto fresh = render::make_video_decoder(render::video_codec::h264);
  if (!fresh) return std::nullopt;
  return decode(**fresh, f);
}

// A server and a client of it; join_video joins with the video formats at
// 64x48 and gives the first frame.
class Video : public ::testing::Test {
 protected:
  std::optional<ws_client::frame> join_video() {
    if (!c.join(srv.editor_token(), 64, 48, "lobby", video_formats)) return std::nullopt;
    return c.next_frame();
  }

  tiny_site site;
  test_server srv{site};
  ws_client c{srv.port()};
};

// Holds KeyW for a moment so the camera moves and a new frame is rendered.
void nudge(ws_client& c) {
  c.send(R"({"type":"key","code":"KeyW","down":true})");
  std::this_thread::sleep_for(50ms);
  c.send(R"({"type":"key","code":"KeyW","down":false})");
}

// The next frame after acking `previous`, having moved the camera.
std::optional<ws_client::frame> next_after(ws_client& c, const ws_client::frame& previous) {
  c.ack(previous.header.frame);
  nudge(c);
  return c.next_frame();
}

// Acks frames until none comes for a while (the camera has stopped); the last.
std::optional<ws_client::frame> drain(ws_client& c, ws_client::frame last) {
  while (auto f = c.next_frame(400ms)) {
    c.ack(f->header.frame);
    last = std::move(*f);
  }
  return last;
}

TEST_F(Video, AClientThatTakesH264GetsAKeyframeFirstThenDeltaFrames) {
  auto first = join_video();
  ASSERT_TRUE(first);
  EXPECT_EQ(first->header.format, frame_format::h264);
  EXPECT_TRUE(first->header.keyframe);
  EXPECT_EQ(first->header.width, 64);
  auto decoder = render::make_video_decoder(render::video_codec::h264);
  ASSERT_TRUE(decoder);
  EXPECT_EQ(decode(**decoder, *first), (std::pair{64, 48}));
  auto second = next_after(c, *first);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->header.format, frame_format::h264);
  EXPECT_FALSE(second->header.keyframe);
  EXPECT_EQ(decode(**decoder, *second), (std::pair{64, 48}));
}

TEST_F(Video, AKeyframeRequestGetsAKeyframeThatDecodesOnItsOwn) {
  auto f = join_video();
  ASSERT_TRUE(f);
  f = next_after(c, *f);
  ASSERT_TRUE(f);
  ASSERT_FALSE(f->header.keyframe);
  c.ack(f->header.frame);
  ASSERT_TRUE(drain(c, *f));
  // The camera is still: the request alone brings a frame.
  c.send(R"({"type":"keyframe"})");
  auto key = c.next_frame();
  ASSERT_TRUE(key);
  EXPECT_TRUE(key->header.keyframe);
  EXPECT_EQ(decode_alone(*key), (std::pair{64, 48}));
}

TEST_F(Video, ANewViewSizeStartsWithAKeyframeAndAnOddSizeLosesAColumn) {
  auto f = join_video();
  ASSERT_TRUE(f);
  c.ack(f->header.frame);
  c.send(R"({"type":"view","width":81,"height":61})");
  auto resized = c.next_frame();
  ASSERT_TRUE(resized);
  EXPECT_TRUE(resized->header.keyframe);
  EXPECT_EQ(resized->header.width, 80);
  EXPECT_EQ(resized->header.height, 60);
  EXPECT_EQ(decode_alone(*resized), (std::pair{80, 60}));
}

TEST_F(Video, ClientsThatDoNotAskGetJpegAndMayNotSwitchToH264) {
  ws_client plain(srv.port());
  ASSERT_TRUE(plain.join(srv.editor_token()));
  auto f = plain.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.format, frame_format::jpeg);
  EXPECT_FALSE(f->header.keyframe);
  plain.send(R"({"type":"view","format":"h264","seq":4})");
  auto err = plain.next_of_type("error");
  ASSERT_TRUE(err);
  EXPECT_EQ(err->at("code").as_string(), "invalid_argument");
  // A keyframe request from a JPEG client changes nothing.
  plain.ack(f->header.frame);
  plain.send(R"({"type":"keyframe"})");
  EXPECT_FALSE(plain.next_frame(500ms));

  ws_client jpeg_only(srv.port());
  ASSERT_TRUE(jpeg_only.join(srv.editor_token(), 64, 48, "lobby", {"jpeg", "av1"}));
  auto j = jpeg_only.next_frame();
  ASSERT_TRUE(j);
  EXPECT_EQ(j->header.format, frame_format::jpeg);
}

TEST_F(Video, AVideoClientMaySwitchToJpegAndBackToAKeyframe) {
  auto f = join_video();
  ASSERT_TRUE(f);
  c.ack(f->header.frame);
  c.send(R"({"type":"view","format":"jpeg"})");
  f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.format, frame_format::jpeg);
  EXPECT_TRUE(render::decode_jpeg(bytes_of(f->image)));
  c.ack(f->header.frame);
  c.send(R"({"type":"view","format":"h264"})");
  f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.format, frame_format::h264);
  EXPECT_TRUE(f->header.keyframe);
}

TEST_F(Video, AStreamMessageReportsTheWindowTheRoundTripAndTheBitrate) {
  ASSERT_TRUE(join_video());
  // Turning keeps frames coming; each is acked as it arrives.
  c.send(R"({"type":"keys","down":["KeyL"]})");
  std::optional<json::object> report;
  const auto deadline = std::chrono::steady_clock::now() + test::long_wait;
  while (!report && std::chrono::steady_clock::now() < deadline) {
    auto m = c.next();
    if (!m) break;
    if (m->binary) {
      if (auto h = read_frame_header(bytes_of(m->data))) c.ack(h->frame);
      continue;
    }
    json::value v = json::parse(m->data);
    if (v.as_object().at("type").as_string() == "stream") report = v.as_object();
  }
  ASSERT_TRUE(report);
  EXPECT_EQ(report->at("format").as_string(), "h264");
  const auto window = report->at("window").to_number<int>();
  EXPECT_GE(window, 1);
  EXPECT_LE(window, 16);
  EXPECT_GE(report->at("rtt_ms").to_number<double>(), 0.0);
  EXPECT_GE(report->at("min_rtt_ms").to_number<double>(), 0.0);
  // 64x48 needs no more than the floor, and is never halved.
  EXPECT_EQ(report->at("bitrate_kbps").to_number<int>(), 300);
  EXPECT_EQ(json::serialize(report->at("size")), "[64,48]");
}

// hello.frame_header 2: every frame, JPEG or H.264, says the camera it was
// rendered from; a client that does not ask gets the 28-byte header.
TEST_F(Video, FramesCarryTheirCameraForAClientThatAsks) {
  for (const bool video : {false, true}) {
    ws_client w(srv.port());
    json::object hello{
        {"type", "hello"}, {"protocol", 1}, {"session", "lobby"}, {"token", srv.editor_token()},
        {"width", 64},     {"height", 48},  {"frame_header", 2}};
    if (video) hello["formats"] = json::array{"h264", "jpeg"};
    w.send(json::serialize(hello));
    auto welcome = w.next_of_type("welcome");
    ASSERT_TRUE(welcome);
    auto f = w.next_frame();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->header.format, video ? frame_format::h264 : frame_format::jpeg);
    ASSERT_TRUE(f->header.camera);
    const auto& cam = welcome->at("camera").as_object();
    EXPECT_NEAR(f->header.camera->yaw, cam.at("yaw").to_number<double>(), 1e-3);
    EXPECT_NEAR(f->header.camera->pitch, cam.at("pitch").to_number<double>(), 1e-3);
    EXPECT_EQ(f->header.camera->fov, 60.0f);
    if (!video) {
      EXPECT_TRUE(render::decode_jpeg(bytes_of(f->image)));
    }
    // The frame after a turn says the camera that turn gave.
    w.send(R"({"type":"set_camera","yaw":30,"pitch":-10,"seq":5})");
    for (int i = 0; i < 100 && f && f->header.seq < 5; ++i) {
      w.ack(f->header.frame);
      f = w.next_frame();
    }
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->header.camera);
    EXPECT_EQ(f->header.seq, 5u);
    EXPECT_NEAR(f->header.camera->yaw, 30.0, 1e-3);
    EXPECT_NEAR(f->header.camera->pitch, -10.0, 1e-3);
  }
  ws_client plain(srv.port());
  ASSERT_TRUE(plain.join(srv.editor_token()));
  auto p = plain.next_frame();
  ASSERT_TRUE(p);
  EXPECT_FALSE(p->header.camera);
}

// Frames until none has come for `quiet`, each acked as it arrives.
std::vector<ws_client::frame> frames_until_quiet(ws_client& c, std::chrono::milliseconds quiet) {
  std::vector<ws_client::frame> got;
  while (auto f = c.next_frame(quiet)) {
    c.ack(f->header.frame);
    got.push_back(std::move(*f));
  }
  return got;
}

// PSNR of a decoded stream picture against a lossless picture of the same view.
double psnr_against(const render::yuv_picture& decoded, const render::image& truth) {
  render::yuv_picture t;
  render::rgba_to_yuv(truth, t);
  return render::yuv_psnr(decoded, t);
}

// The project's default level (textured: a moving frame loses detail) with
// its sprites taken out, so that nothing moves unless the camera does.
struct still_default_level {
  still_default_level() {
    std::ifstream in(test::source_dir() / "levels" / "default.json");
    std::stringstream text;
    text << in.rdbuf();
    json::value level = json::parse(text.str());
    level.as_object()["sprites"] = json::array{};
    dir.write("levels/default.json", json::serialize(level));
    // Copied: a level's assets must lie inside its folder, links out refused.
    std::filesystem::copy(test::source_dir() / "levels" / "assets", dir.path() / "levels" / "assets",
                          std::filesystem::copy_options::recursive);
    dir.write("web/index.html", "<!doctype html>\n");
  }
  test::temp_dir dir;
};

TEST(StillVideo, AfterAMoveStopsOneSharperKeyframeComesThenNothing) {
  still_default_level site;
  test_server srv(site.dir.path() / "levels", site.dir.path() / "web");
  ws_client c(srv.port());
  // 320x240 at its bitrate (333 kbit/s) shows the loss of a moving frame.
  ASSERT_TRUE(c.join(srv.editor_token(), 320, 240, "lobby", video_formats));
  // Asked for, so the server does not pick JPEG on a busy machine.
  c.send(R"({"type":"view","format":"h264"})");
  const auto joined = frames_until_quiet(c, 1000ms);
  // Long enough for a few frames of the move in a sanitizer build too.
  c.send(R"({"type":"keys","down":["KeyW"]})");
  std::this_thread::sleep_for(600ms);
  c.send(R"({"type":"keys","down":[]})");
  // No sprite walks in this level: once the camera stops, nothing changes.
  const auto got = frames_until_quiet(c, 1500ms);
  ASSERT_GE(got.size(), 3u);
  const auto& refresh = got.back();
  const auto& moving = got[got.size() - 2];
  EXPECT_TRUE(refresh.header.keyframe);
  EXPECT_EQ(std::count_if(got.begin(), got.end(), [](const auto& f) { return f.header.keyframe; }), 1);
  EXPECT_GT(refresh.image.size(), moving.image.size());
  // Sharper: closer to a lossless (PNG) frame of the same still camera.
  auto decoder = render::make_video_decoder(render::video_codec::h264);
  ASSERT_TRUE(decoder);
  render::yuv_picture moving_pic, refresh_pic;
  for (const auto& f : joined) ASSERT_TRUE((*decoder)->decode(bytes_of(f.image), moving_pic));
  for (const auto& f : got) {
    render::yuv_picture& out = &f == &refresh ? refresh_pic : moving_pic;
    ASSERT_TRUE((*decoder)->decode(bytes_of(f.image), out));
  }
  c.send(R"({"type":"view","format":"png"})");
  auto png = c.next_frame();
  ASSERT_TRUE(png);
  ASSERT_EQ(png->header.format, frame_format::png);
  auto truth = render::decode_png(bytes_of(png->image));
  ASSERT_TRUE(truth);
  // About 45 dB against 31 when written.
  EXPECT_GT(psnr_against(refresh_pic, *truth), psnr_against(moving_pic, *truth) + 3.0);
}

// A client that acks as a 100 kbit/s link would deliver (each frame acked
// once its bytes would have crossed it): under half the floor, its 640x360
// view is streamed at 320x180, starting with a keyframe; picks are in the
// half-size frame's pixels; once it acks at once again, 640x360 comes back.
class SlowLinkVideo : public ::testing::Test {
 protected:
  using clock = std::chrono::steady_clock;

  // The next message, acking frames as the link would deliver them (slow) or
  // at once, and holding the turn key so that frames keep coming.
  std::optional<ws_client::message> pump(bool slow) {
    const auto now = clock::now();
    if (now >= keys_at_) {
      c.send(R"({"type":"keys","down":["KeyL"]})");
      keys_at_ = now + 250ms;
    }
    while (!acks_.empty() && (!slow || acks_.front().first <= now)) {
      c.ack(acks_.front().second);
      acks_.pop_front();
    }
    auto m = c.next(10ms);
    if (!m || !m->binary) return m;
    if (auto h = read_frame_header(bytes_of(m->data))) {
      constexpr double link_bytes_per_second = 100e3 / 8;
      link_free_ = std::max(link_free_, now) +
                   std::chrono::duration_cast<clock::duration>(
                       std::chrono::duration<double>(double(m->data.size()) / link_bytes_per_second));
      acks_.emplace_back(link_free_, h->frame);
    }
    return m;
  }

  // Frames until one `width` wide came, within 30 s.
  std::optional<ws_client::frame> frame_of_width(int width, bool slow) {
    for (const auto deadline = clock::now() + 30s; clock::now() < deadline;) {
      auto m = pump(slow);
      if (!m || !m->binary) continue;
      auto h = read_frame_header(bytes_of(m->data));
      if (!h) return std::nullopt;
      if (h->width != width) continue;
      const auto image = bytes_of(m->data).subspan(header_bytes(*h));
      return ws_client::frame{*h, std::string(image.begin(), image.end())};
    }
    return std::nullopt;
  }

  // The answer to a pick at (x, y), a picked or an error message.
  std::optional<json::object> pick(int x, int y, int seq) {
    c.send(json::serialize(json::object{{"type", "pick"}, {"seq", seq}, {"x", x}, {"y", y}}));
    for (const auto deadline = clock::now() + test::long_wait; clock::now() < deadline;) {
      auto m = pump(true);
      if (!m || m->binary) continue;
      json::object o = json::parse(m->data).as_object();
      if (o.contains("re") && o.at("re").to_number<int>() == seq) return o;
    }
    return std::nullopt;
  }

  still_default_level site;
  test_server srv{site.dir.path() / "levels", site.dir.path() / "web"};
  ws_client c{srv.port()};
  std::deque<std::pair<clock::time_point, std::uint32_t>> acks_;  // (when, frame)
  clock::time_point link_free_ = clock::now(), keys_at_{};
};

TEST_F(SlowLinkVideo, UnderHalfTheFloorFramesComeAtHalfTheViewSizeAndComeBack) {
  ASSERT_TRUE(c.join(srv.editor_token(), 640, 360, "lobby", video_formats));
  c.send(R"({"type":"view","format":"h264"})");
  auto half = frame_of_width(320, true);
  ASSERT_TRUE(half) << "no 320-wide frame within 30 s of a 100 kbit/s link";
  EXPECT_EQ(half->header.height, 180);
  EXPECT_TRUE(half->header.keyframe);
  EXPECT_EQ(decode_alone(*half), (std::pair{320, 180}));
  // A pick is in the last frame's pixels: inside 320x180, and not past it.
  auto picked = pick(160, 90, 1);
  ASSERT_TRUE(picked);
  EXPECT_EQ(picked->at("type").as_string(), "picked") << json::serialize(*picked);
  auto refused = pick(400, 90, 2);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->at("code").as_string(), "invalid_argument") << json::serialize(*refused);
  // The link is fast again: the view's own size comes back.
  auto full = frame_of_width(640, false);
  ASSERT_TRUE(full) << "no 640-wide frame within 30 s of prompt acks";
  EXPECT_TRUE(full->header.keyframe);
  EXPECT_EQ(decode_alone(*full), (std::pair{640, 360}));
}

// On loopback with the render workers busy (1920x1080 of the textured level
// at up to 120 fps: well over a frame period a frame), the server picks JPEG
// for a client that did not ask; the stream goes on, each frame valid.
TEST(FormatPickE2e, ALoopbackClientWithBusyWorkersGetsJpegAndValidFrames) {
  still_default_level site;
  test_server srv(site.dir.path() / "levels", site.dir.path() / "web");
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token(), 1920, 1080, "lobby", video_formats));
  c.send(R"({"type":"view","max_fps":120})");
  auto decoder = render::make_video_decoder(render::video_codec::h264);
  ASSERT_TRUE(decoder);
  render::yuv_picture picture;
  std::optional<json::object> report;
  std::optional<std::string> jpeg_why;  // what the report right after the switch to JPEG said
  int jpeg_frames = 0, video_frames = 0;
  auto keys_at = std::chrono::steady_clock::now();
  const auto deadline = keys_at + test::long_wait;
  // Until three JPEG frames came, or the link turned out not loopback-like
  // (a slow build: the rule keeps video then).
  while (jpeg_frames < 3 && std::chrono::steady_clock::now() < deadline) {
    if (std::chrono::steady_clock::now() >= keys_at) {
      c.send(R"({"type":"keys","down":["KeyL"]})");  // turning keeps frames coming
      keys_at += 250ms;
    }
    auto m = c.next(250ms);
    if (!m) continue;
    if (!m->binary) {
      json::object o = json::parse(m->data).as_object();
      if (o.at("type").as_string() != "stream") continue;
      if (!jpeg_why && o.at("format").as_string() == "jpeg")
        jpeg_why = std::string(o.at("format_why").as_string());
      report = std::move(o);
      continue;
    }
    auto h = read_frame_header(bytes_of(m->data));
    ASSERT_TRUE(h);
    const auto image = bytes_of(m->data).subspan(header_bytes(*h));
    if (h->format == frame_format::h264) {
      ++video_frames;
      EXPECT_TRUE((*decoder)->decode(image, picture));
    } else {
      ASSERT_EQ(h->format, frame_format::jpeg);
      ++jpeg_frames;
      auto jpeg = render::decode_jpeg(image);
      ASSERT_TRUE(jpeg);
      EXPECT_EQ(jpeg->width, 1920);
    }
    c.ack(h->frame);
    if (report && report->at("min_rtt_ms").to_number<double>() >= 5.0 && video_frames > 200) break;
  }
  ASSERT_TRUE(report);
  EXPECT_GT(video_frames, 0);
  const std::string why(report->at("format_why").as_string());
  if (jpeg_frames == 0) {
    // Not loopback-like here: video stays, and the report says why.
    EXPECT_GE(report->at("min_rtt_ms").to_number<double>(), 5.0) << json::serialize(*report);
    EXPECT_EQ(why.rfind("video", 0), 0u) << why;
    return;
  }
  EXPECT_EQ(jpeg_frames, 3);
  // The switch was reported at once, with its reason. (A build too slow for
  // JPEG's frames at this size may have switched back to video since.)
  ASSERT_TRUE(jpeg_why);
  EXPECT_EQ(jpeg_why->rfind("JPEG", 0), 0u) << *jpeg_why;
}

TEST(NoVideo, TheServerSendsJpegToEveryone) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.video = false; });
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token(), 64, 48, "lobby", video_formats));
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.format, frame_format::jpeg);
}

TEST_F(Video, BadFormatsAreRefused) {
  c.send(R"({"type":"hello","protocol":1,"session":"lobby","token":")" + srv.editor_token() +
         R"(","formats":"h264"})");
  auto err = c.next_of_type("error");
  ASSERT_TRUE(err);
  EXPECT_EQ(err->at("code").as_string(), "invalid_argument");
  EXPECT_NE(std::string(err->at("message").as_string()).find("hello.formats"), std::string::npos);
}

}  // namespace
}  // namespace roomcast::server
