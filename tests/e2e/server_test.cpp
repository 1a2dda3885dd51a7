#include "server/server.hpp"

#include <gtest/gtest.h>

#include <thread>

#include <cmath>
#include <fstream>
#include <sstream>

#include <boost/json.hpp>

#include "renderer/image_io.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::bytes_of;
using test::long_wait;
using test::test_server;
using test::tiny_site;
using test::ws_client;

std::string text(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && v->is_string() ? std::string(v->as_string()) : std::string();
}

// The camera of participant `id` in a presence message.
level::camera_doc camera_in(const json::object& presence, const std::string& id) {
  level::camera_doc c;
  for (const json::value& p : presence.at("participants").as_array()) {
    if (p.as_object().at("id").as_string() != id) continue;
    const json::object& cam = p.as_object().at("camera").as_object();
    const json::array& pos = cam.at("position").as_array();
    c.position = {pos[0].to_number<double>(), pos[1].to_number<double>(), pos[2].to_number<double>()};
    c.yaw = cam.at("yaw").to_number<double>();
    c.pitch = cam.at("pitch").to_number<double>();
  }
  return c;
}

// Reads until nothing arrives for `quiet`, acking frames; the last presence
// seen. The header of the first frame read goes to `first_frame`, if given.
std::optional<json::object> last_presence_after_quiet(ws_client& c, std::chrono::milliseconds quiet,
                                                      std::optional<frame_header>* first_frame = nullptr) {
  std::optional<json::object> last;
  const auto deadline = std::chrono::steady_clock::now() + long_wait;
  while (std::chrono::steady_clock::now() < deadline) {
    auto m = c.next(quiet);
    if (!m) return last;
    if (m->binary) {
      auto h = read_frame_header(bytes_of(m->data));
      if (h) c.ack(h->frame);
      if (h && first_frame && !*first_frame) *first_frame = h;
      continue;
    }
    json::value v = json::parse(m->data);
    if (text(v.as_object(), "type") == "presence") last = v.as_object();
  }
  return last;
}

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Server, HelloGetsWelcomeWithTheDefaultLevel) {
  const auto levels = test::source_dir() / "levels";
  const json::object file = json::parse(read_all(levels / "default.json")).as_object();
  tiny_site site;
  test_server srv(levels, site.web());
  ws_client c(srv.port());
  c.send(json::serialize(json::object{{"type", "hello"},
                                      {"protocol", 1},
                                      {"session", "lobby"},
                                      {"token", srv.editor_token()},
                                      {"name", "Ann"},
                                      {"seq", 3},
                                      {"width", 64},
                                      {"height", 48}}));
  auto w = c.next_of_type("welcome");
  ASSERT_TRUE(w);
  EXPECT_EQ(w->at("protocol").to_number<int>(), 1);
  EXPECT_EQ(w->at("re").to_number<int>(), 3);
  EXPECT_EQ(text(*w, "session"), "lobby");
  EXPECT_EQ(text(*w, "role"), "editor");
  EXPECT_EQ(text(*w, "client_id").substr(0, 1), "c");
  EXPECT_EQ(w->at("op_seq").to_number<int>(), 0);
  const json::object& scene = w->at("scene").as_object();
  EXPECT_EQ(scene.at("models").as_array().size(), file.at("models").as_array().size());
  EXPECT_EQ(scene.at("sprites").as_array().size(), file.at("sprites").as_array().size());
  EXPECT_EQ(scene.at("lights").as_array().size(), file.at("lights").as_array().size());
  EXPECT_EQ(w->at("camera").as_object().at("position"), file.at("spawn").as_object().at("position"));
  const json::array& people = w->at("participants").as_array();
  ASSERT_EQ(people.size(), 1u);
  EXPECT_EQ(text(people[0].as_object(), "name"), "Ann");
  EXPECT_EQ(text(people[0].as_object(), "id"), text(*w, "client_id"));
  EXPECT_TRUE(people[0].as_object().at("selection").is_null());
  EXPECT_EQ(text(people[0].as_object(), "color").size(), 7u);
  auto presence = c.next_of_type("presence");
  ASSERT_TRUE(presence);
  EXPECT_EQ(presence->at("participants").as_array().size(), 1u);
}

TEST(Server, ViewerTokenJoinsAsViewer) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  auto w = c.join(srv.viewer_token());
  ASSERT_TRUE(w);
  EXPECT_EQ(text(*w, "role"), "viewer");
}

TEST(Server, FirstFrameHasAValidHeaderAndDecodesToTheRequestedSize) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token(), 80, 60));
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.frame, 1u);
  EXPECT_EQ(f->header.seq, 0u);
  EXPECT_EQ(f->header.width, 80);
  EXPECT_EQ(f->header.height, 60);
  EXPECT_EQ(f->header.format, frame_format::jpeg);
  auto img = render::decode_jpeg(bytes_of(f->image));
  ASSERT_TRUE(img.ok()) << img.message();
  EXPECT_EQ(img->width, 80);
  EXPECT_EQ(img->height, 60);
}

TEST(Server, ViewChangesSizeAndFormat) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  auto first = c.next_frame();
  ASSERT_TRUE(first);
  c.ack(first->header.frame);
  c.send(R"({"type":"view","seq":9,"width":40,"height":30,"format":"png"})");
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.frame, 2u);
  EXPECT_EQ(f->header.seq, 9u);
  EXPECT_EQ(f->header.format, frame_format::png);
  auto img = render::decode_png(bytes_of(f->image));
  ASSERT_TRUE(img.ok()) << img.message();
  EXPECT_EQ(img->width, 40);
  EXPECT_EQ(img->height, 30);
}

TEST(Server, HoldingKeyWMovesForwardAtWalkingSpeed) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  auto w = c.join(srv.editor_token());
  ASSERT_TRUE(w);
  const std::string id = text(*w, "client_id");
  c.send(R"({"type":"key","code":"KeyW","down":true,"seq":1})");
  std::this_thread::sleep_for(500ms);
  c.send(R"({"type":"key","code":"KeyW","down":false,"seq":2})");
  // Once the camera stops, the last presence holds where it stopped.
  auto presence = last_presence_after_quiet(c, 1500ms);
  ASSERT_TRUE(presence);
  const level::camera_doc cam = camera_in(*presence, id);
  // Spawn (0, 0.5, 3), yaw 0: forward is -Z; 3 m/s for about 0.5 s.
  const double moved = 3.0 - cam.position[2];
  EXPECT_GT(moved, 1.0);
  EXPECT_LT(moved, 2.2);
  EXPECT_NEAR(cam.position[0], 0.0, 1e-6);
  EXPECT_NEAR(cam.position[1], 0.5, 1e-6);
  EXPECT_NEAR(cam.yaw, 0.0, 1e-9);
}

TEST(Server, StillCameraGetsNoFurtherFrames) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  c.ack(f->header.frame);
  EXPECT_FALSE(c.next_frame(800ms));
}

TEST(Server, ClientThatNeverAcksGetsAtMostTwoFramesWhileOthersKeepGoing) {
  tiny_site site;
  test_server srv(site);
  ws_client slow(srv.port());
  ws_client fast(srv.port());
  ASSERT_TRUE(slow.join(srv.editor_token()));
  ASSERT_TRUE(fast.join(srv.viewer_token()));
  int slow_frames = 0, fast_frames = 0;
  const auto end = std::chrono::steady_clock::now() + 2500ms;
  auto next_keys = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < end || fast_frames < 6) {
    if (std::chrono::steady_clock::now() > end + long_wait) break;
    if (std::chrono::steady_clock::now() >= next_keys) {
      // Both keep turning, so both views keep changing; keys is refreshed as the protocol asks.
      slow.send(R"({"type":"keys","down":["KeyJ"]})");
      fast.send(R"({"type":"keys","down":["KeyL"]})");
      next_keys += 200ms;
    }
    while (auto m = slow.next(0ms))
      if (m->binary) ++slow_frames;
    if (auto f = fast.next_frame(50ms)) {
      ++fast_frames;
      fast.ack(f->header.frame);
    }
  }
  while (auto m = slow.next(200ms))
    if (m->binary) ++slow_frames;
  EXPECT_GE(slow_frames, 1);
  EXPECT_LE(slow_frames, 2);
  EXPECT_GE(fast_frames, 6);
}

TEST(Server, ClientThatStopsReadingDoesNotHoldUpOthers) {
  namespace asio = boost::asio;
  namespace websocket = boost::beast::websocket;
  tiny_site site;
  test_server srv(site);
  // A client that writes but never reads: it acks frames one by one without
  // taking them off its socket, which holds big frames it will never read.
  asio::io_context ioc;
  websocket::stream<asio::ip::tcp::socket> stuck(ioc);
  stuck.next_layer().open(asio::ip::tcp::v4());
  stuck.next_layer().set_option(asio::socket_base::receive_buffer_size(4096));
  stuck.next_layer().connect({asio::ip::make_address("127.0.0.1"), srv.port()});
  stuck.handshake("127.0.0.1", "/ws");
  stuck.text(true);
  stuck.write(asio::buffer(json::serialize(json::object{{"type", "hello"},
                                                        {"protocol", 1},
                                                        {"session", "lobby"},
                                                        {"token", srv.editor_token()},
                                                        {"width", 1920},
                                                        {"height", 1080}})));
  stuck.write(asio::buffer(std::string(R"({"type":"view","quality":100})")));

  ws_client fast(srv.port());
  ASSERT_TRUE(fast.join(srv.viewer_token()));
  int fast_frames = 0;
  std::uint32_t blind_ack = 0;
  const auto end = std::chrono::steady_clock::now() + 3s;
  auto next_keys = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < end || fast_frames < 10) {
    if (std::chrono::steady_clock::now() > end + long_wait) break;
    if (std::chrono::steady_clock::now() >= next_keys) {
      stuck.write(asio::buffer(std::string(R"({"type":"keys","down":["KeyJ"]})")));
      stuck.write(asio::buffer(json::serialize(json::object{{"type", "ack"}, {"frame", ++blind_ack}})));
      fast.send(R"({"type":"keys","down":["KeyL"]})");
      next_keys += 200ms;
    }
    if (auto f = fast.next_frame(50ms)) {
      ++fast_frames;
      fast.ack(f->header.frame);
    }
  }
  EXPECT_GE(fast_frames, 10);
  boost::system::error_code ec;
  stuck.next_layer().close(ec);
}

TEST(Server, AckLetsTheNextFrameThrough) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  c.send(R"({"type":"keys","down":["KeyL"]})");
  std::uint32_t last = 0;
  for (int i = 0; i < 5; ++i) {
    auto f = c.next_frame();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->header.frame, last + 1);  // numbered in order, none skipped
    last = f->header.frame;
    c.ack(last);
  }
  c.send(R"({"type":"keys","down":[]})");
}

TEST(Server, ClientThatCatchesUpGetsTheNewestPictureNotAStaleOne) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  auto first = c.next_frame();
  ASSERT_TRUE(first);
  c.send(R"({"type":"set_camera","seq":10,"position":[0,0.5,3.2],"yaw":0,"pitch":0})");
  auto second = c.next_frame();
  ASSERT_TRUE(second);
  EXPECT_EQ(second->header.seq, 10u);
  // Two frames un-acked: a third is rendered and waits; then the camera moves again.
  c.send(R"({"type":"set_camera","seq":11,"position":[0,0.5,3.4],"yaw":0,"pitch":0})");
  std::this_thread::sleep_for(500ms);
  c.send(R"({"type":"set_camera","seq":12,"position":[0,0.5,3.6],"yaw":0,"pitch":0})");
  std::this_thread::sleep_for(300ms);
  c.ack(second->header.frame);
  auto third = c.next_frame();
  ASSERT_TRUE(third);
  EXPECT_EQ(third->header.seq, 12u) << "the frame that waited showed an older camera";
}

TEST(Server, WrongTokenIsRefusedAndClosedWith1008) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  c.send(R"({"type":"hello","protocol":1,"session":"lobby","token":"nope","seq":1})");
  auto e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "unauthorized");
  EXPECT_EQ(e->at("re").to_number<int>(), 1);
  EXPECT_EQ(c.wait_closed(), std::optional<std::uint16_t>(1008));
}

TEST(Server, UnknownSessionIsNotFound) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  c.send(json::serialize(json::object{
      {"type", "hello"}, {"protocol", 1}, {"session", "elsewhere"}, {"token", srv.editor_token()}}));
  auto e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "not_found");
  EXPECT_TRUE(c.join(srv.editor_token()));  // still open
}

TEST(Server, ErrorsKeepTheConnectionUsable) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  c.send(R"({"type":"key","code":"KeyW","down":true,"seq":4})");
  auto e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "not_joined");
  EXPECT_EQ(e->at("re").to_number<int>(), 4);

  c.send("{not json");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "bad_json");

  ASSERT_TRUE(c.join(srv.editor_token()));
  auto first = c.next_frame();
  ASSERT_TRUE(first);
  c.ack(first->header.frame);

  c.send(R"({"type":"dance","seq":7})");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "unknown_type");
  EXPECT_EQ(e->at("re").to_number<int>(), 7);

  c.send(R"({"type":"view","width":5,"height":30})");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");
  EXPECT_EQ(text(*e, "message"), "view.width: must be an integer in 16..3840");

  c.send(R"({"type":"view","format":"gif"})");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");

  c.send(R"({"type":"set_camera","position":[0,1e400,0]})");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");

  c.send("[1,2,3]");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "bad_json");

  // Nothing changed, and a valid message still works.
  c.send(R"({"type":"view","width":32,"height":24,"seq":8})");
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.width, 32);
  EXPECT_EQ(f->header.height, 24);
  EXPECT_EQ(f->header.seq, 8u);
}

TEST(Server, OneMebibyteMessageIsClosedWith1009) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  c.send(R"({"type":"look","pad":")" + std::string(1 << 20, 'x') + "\"}");
  EXPECT_EQ(c.wait_closed(), std::optional<std::uint16_t>(1009));
}

TEST(Server, InvalidUtf8IsClosedWith1007) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  c.send("{\"type\":\"look\",\"x\":\"\xff\xfe\"}");
  EXPECT_EQ(c.wait_closed(), std::optional<std::uint16_t>(1007));
}

TEST(Server, BinaryMessagesAreRefusedAndTheConnectionStays) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  c.send_binary("{\"type\":\"hello\"}");
  auto e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "bad_json");
  EXPECT_TRUE(c.join(srv.editor_token()));
}

TEST(Server, MessagesRightAfterHelloWaitForWelcome) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  c.send(json::serialize(json::object{{"type", "hello"},
                                      {"protocol", 1},
                                      {"session", "lobby"},
                                      {"token", srv.editor_token()},
                                      {"width", 64},
                                      {"height", 48}}));
  c.send(R"({"type":"view","width":24,"height":20,"seq":3})");
  ASSERT_TRUE(c.next_of_type("welcome"));
  // The view was applied before the first frame, or right after it.
  for (int i = 0; i < 2; ++i) {
    auto f = c.next_frame();
    ASSERT_TRUE(f);
    c.ack(f->header.frame);
    if (f->header.width == 24) {
      EXPECT_EQ(f->header.height, 20);
      EXPECT_EQ(f->header.seq, 3u);
      return;
    }
  }
  FAIL() << "no frame of the size asked for";
}

TEST(Server, EditIsForbiddenForViewersAndAppliedForEditors) {
  tiny_site site;
  test_server srv(site);
  ws_client viewer(srv.port());
  ws_client editor(srv.port());
  ASSERT_TRUE(viewer.join(srv.viewer_token()));
  ASSERT_TRUE(editor.join(srv.editor_token()));
  const std::string edit = R"({"type":"edit","seq":12,"op":"remove_model","id":"m1"})";
  viewer.send(edit);
  auto e = viewer.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "forbidden");
  EXPECT_EQ(e->at("re").to_number<int>(), 12);
  editor.send(edit);
  auto applied = editor.next_of_type("applied");
  ASSERT_TRUE(applied);
  EXPECT_EQ(applied->at("re").to_number<int>(), 12);
  EXPECT_EQ(applied->at("op_seq").to_number<int>(), 1);
}

TEST(Server, PresenceOnJoinAndLeave) {
  tiny_site site;
  test_server srv(site);
  ws_client a(srv.port());
  auto wa = a.join(srv.editor_token());
  ASSERT_TRUE(wa);
  ASSERT_TRUE(a.next_of_type("presence"));
  std::string b_id;
  {
    ws_client b(srv.port());
    auto wb = b.join(srv.viewer_token());
    ASSERT_TRUE(wb);
    b_id = text(*wb, "client_id");
    EXPECT_NE(b_id, text(*wa, "client_id"));
    EXPECT_EQ(wb->at("participants").as_array().size(), 2u);
    auto p = a.next_of_type("presence");
    ASSERT_TRUE(p);
    ASSERT_EQ(p->at("participants").as_array().size(), 2u);
    const auto& entries = p->at("participants").as_array();
    EXPECT_NE(entries[0].as_object().at("color"), entries[1].as_object().at("color"));
    b.close();
  }
  auto p = a.next_of_type("presence");
  ASSERT_TRUE(p);
  ASSERT_EQ(p->at("participants").as_array().size(), 1u);
  EXPECT_EQ(text(p->at("participants").as_array()[0].as_object(), "id"), text(*wa, "client_id"));
}

TEST(Server, SetCameraTeleportsClampsPitchAndTagsTheFrame) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  auto w = c.join(srv.editor_token());
  ASSERT_TRUE(w);
  auto first = c.next_frame();
  ASSERT_TRUE(first);
  c.ack(first->header.frame);
  c.send(R"({"type":"set_camera","seq":42,"position":[1,2,5],"yaw":30,"pitch":120})");
  // The presence may come before the frame or after it: one pass reads both.
  std::optional<frame_header> f;
  auto presence = last_presence_after_quiet(c, 1000ms, &f);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->seq, 42u);
  ASSERT_TRUE(presence);
  const level::camera_doc cam = camera_in(*presence, text(*w, "client_id"));
  EXPECT_EQ(cam.position, (level::vec3{1, 2, 5}));
  EXPECT_DOUBLE_EQ(cam.yaw, 30);
  EXPECT_DOUBLE_EQ(cam.pitch, 89);
}

TEST(Server, LookTurnsTheCamera) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  auto w = c.join(srv.editor_token());
  ASSERT_TRUE(w);
  c.send(R"({"type":"look","dyaw":-2.5,"dpitch":1})");
  auto presence = last_presence_after_quiet(c, 1000ms);
  ASSERT_TRUE(presence);
  const level::camera_doc cam = camera_in(*presence, text(*w, "client_id"));
  EXPECT_DOUBLE_EQ(cam.yaw, -2.5);
  EXPECT_DOUBLE_EQ(cam.pitch, 1);
}

TEST(Server, SelectShowsInPresenceAndUnknownIdsAreNotFound) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  c.send(R"({"type":"select","id":"m9","seq":2})");
  auto e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "not_found");
  c.send(R"({"type":"select","id":"m1"})");
  for (;;) {
    auto p = c.next_of_type("presence");
    ASSERT_TRUE(p);
    const json::value& sel = p->at("participants").as_array()[0].as_object().at("selection");
    if (sel.is_string()) {
      EXPECT_EQ(sel.as_string(), "m1");
      break;
    }
  }
}

TEST(Server, PickReportsTheModelUnderThePixel) {
  tiny_site site;
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token(), 64, 48));
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  c.send(R"({"type":"pick","seq":6,"x":32,"y":30})");
  auto p = c.next_of_type("picked");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->at("re").to_number<int>(), 6);
  ASSERT_TRUE(p->at("object").is_object());
  EXPECT_EQ(text(p->at("object").as_object(), "kind"), "model");
  EXPECT_EQ(text(p->at("object").as_object(), "id"), "m1");
  ASSERT_TRUE(p->at("position").is_array());
  // The cube's front face is at z = 0.5.
  EXPECT_NEAR(p->at("position").as_array()[2].to_number<double>(), 0.5, 1e-3);
  c.send(R"({"type":"pick","seq":7,"x":0,"y":0})");
  p = c.next_of_type("picked");
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->at("object").is_null());
  EXPECT_TRUE(p->at("position").is_null());
}

TEST(Server, AFloodOfMessagesIsRateLimitedAndSlowsNobodyElse) {
  tiny_site site;
  test_server srv(site);
  ws_client flood(srv.port()), other(srv.port());
  ASSERT_TRUE(flood.join(srv.editor_token()));
  ASSERT_TRUE(other.join(srv.viewer_token()));
  // Well over 2 x 300 at once: the burst runs out.
  for (int i = 0; i < 3000; ++i) flood.send(R"({"type":"look","dyaw":0.001,"dpitch":0})");
  auto e = flood.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "rate_limited");
  EXPECT_NE(text(*e, "message").find("messages a second"), std::string::npos) << text(*e, "message");
  // The other client is served as before: a new camera gets a new frame.
  other.send(R"({"type":"set_camera","seq":9,"position":[0.2,0.5,3]})");
  bool fresh = false;
  for (int i = 0; i < 20 && !fresh; ++i) {
    auto f = other.next_frame();
    ASSERT_TRUE(f);
    other.ack(f->header.frame);
    fresh = f->header.seq == 9;
  }
  EXPECT_TRUE(fresh);
  // Once the bucket has refilled, the flooding client is heard again.
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  flood.send(R"({"type":"pick","seq":77,"x":32,"y":30})");
  auto picked = flood.next_of_type("picked");
  ASSERT_TRUE(picked);
  EXPECT_EQ(picked->at("re").to_number<int>(), 77);
}

TEST(Server, MovingSpritesKeepFramesComing) {
  tiny_site site(true);
  test_server srv(site);
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  for (std::uint32_t i = 1; i <= 4; ++i) {
    auto f = c.next_frame();
    ASSERT_TRUE(f) << "frame " << i;
    c.ack(f->header.frame);
  }
}

TEST(Server, MetricsCountFramesAndClients) {
  tiny_site site;
  test_server srv(site);
  {
    ws_client c(srv.port());
    ASSERT_TRUE(c.join(srv.editor_token()));
    ASSERT_TRUE(c.next_frame());
    EXPECT_EQ(srv.get().stats().clients.load(), 1);
    // The server counts a frame once its write completes, which may be after
    // the client has read it.
    const auto deadline = std::chrono::steady_clock::now() + long_wait;
    while (srv.get().stats().frames_sent.load() < 1 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(10ms);
    const auto reply = test::http_request(srv.port(), "/metrics");
    EXPECT_NE(reply.body.find("roomcast_frames_sent_total 1"), std::string::npos) << reply.body;
    EXPECT_NE(reply.body.find("roomcast_clients 1"), std::string::npos);
    c.close();
  }
}

TEST(Server, StopClosesClientsWithGoingAway) {
  tiny_site site;
  auto srv = std::make_unique<test_server>(site);
  ws_client c(srv->port());
  ASSERT_TRUE(c.join(srv->editor_token()));
  srv->get().stop();
  EXPECT_EQ(c.wait_closed(), std::optional<std::uint16_t>(1001));
  srv.reset();
}

}  // namespace
}  // namespace roomcast::server
