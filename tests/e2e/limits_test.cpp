// The server's limits over real WebSockets and HTTP on loopback: message
// size, view size, un-acked frames, upload size, triangles per asset and per
// level. For each: just under works, just over gets its error naming the
// limit, and another client of the server keeps being served.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using namespace std::chrono_literals;
using test::http_call;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;
using test::ws_client;

// A message of exactly `bytes` bytes: `head` (a JSON object's opening
// fields) padded with a string field.
std::string padded(const std::string& head, std::size_t bytes) {
  const std::string open = head + ",\"pad\":\"";
  const std::string close = "\"}";
  return open + std::string(bytes - open.size() - close.size(), 'x') + close;
}

// The client is still served: a camera move it sends shows in a frame.
bool served(ws_client& c, std::uint32_t seq) {
  c.send(json::serialize(json::object{{"type", "set_camera"},
                                      {"seq", seq},
                                      {"position", json::array{0, 0.5, 3.0 + 0.01 * seq}},
                                      {"yaw", 0},
                                      {"pitch", 0}}));
  for (;;) {
    auto f = c.next_frame();
    if (!f) return false;
    c.ack(f->header.frame);
    if (f->header.seq == seq) return true;
  }
}

// An OBJ of `n` separate triangles.
std::string triangles_obj(int n) {
  std::string out;
  for (int i = 0; i < n; ++i) {
    const std::string x = std::to_string(i);
    out += "v " + x + " 0 0\nv " + x + ".5 0 0\nv " + x + " 1 0\n";
  }
  for (int i = 0; i < n; ++i)
    out += "f " + std::to_string(3 * i + 1) + " " + std::to_string(3 * i + 2) + " " +
           std::to_string(3 * i + 3) + "\n";
  return out;
}

// A level of `cubes` cubes (12 triangles each).
std::string cubes_level(int cubes) {
  std::string models;
  for (int i = 0; i < cubes; ++i)
    models +=
        std::string(i ? "," : "") + R"({"asset":"cube.obj","position":[)" + std::to_string(2 * i) + ",0,0]}";
  return R"({"format":"roomcast-level","version":1,"name":"c)" + std::to_string(cubes) + R"(","models":[)" +
         models + "]}";
}

std::string error_code(const test::http_reply& r) {
  boost::system::error_code ec;
  const json::value v = json::parse(r.body, ec);
  if (ec || !v.is_object() || !v.as_object().contains("error")) return "(none)";
  return text(v.as_object().at("error").as_object(), "code");
}

test::http_reply upload(std::uint16_t port, const std::string& name, const std::string& bytes,
                        const std::string& token) {
  return http_call(port, "POST", "/api/assets?name=" + name, bytes, token);
}

TEST(Limits, AMessageOfMaxMessageBytesIsReadOneByteMoreCloses1009) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.max_message_bytes = 2048; });
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  const std::string at_limit = padded(R"({"type":"pick","seq":1,"x":0,"y":0)", 2048);
  ASSERT_EQ(at_limit.size(), 2048u);
  c.send(at_limit);
  auto picked = c.next_of_type("picked");
  ASSERT_TRUE(picked) << "a message of exactly the limit was not handled";
  EXPECT_EQ(picked->at("re").to_number<int>(), 1);

  c.send(padded(R"({"type":"pick","seq":2,"x":0,"y":0)", 2049));
  auto told = c.next_of_type("error");
  ASSERT_TRUE(told);
  EXPECT_EQ(text(*told, "code"), "too_large");
  EXPECT_NE(text(*told, "message").find("--max-message-bytes"), std::string::npos) << text(*told, "message");
  EXPECT_NE(text(*told, "message").find("2048"), std::string::npos) << text(*told, "message");
  EXPECT_EQ(c.wait_closed(), std::optional<std::uint16_t>(1009));
  EXPECT_EQ(c.close_reason(), "too_large");
  EXPECT_TRUE(served(other, 10));
}

TEST(Limits, AViewOverMaxViewWidthOrHeightIsRefusedNamingTheLimit) {
  tiny_site site;
  test_server srv(site, [](server_options& o) {
    o.max_view_width = 96;
    o.max_view_height = 80;
  });
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));

  // A hello over the limit is refused and the client may try again.
  ws_client c(srv.port());
  c.send(R"({"type":"hello","protocol":1,"session":"lobby","seq":3,"width":97,"height":80,"token":")" +
         srv.editor_token() + "\"}");
  auto e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");
  EXPECT_EQ(e->at("re").to_number<int>(), 3);
  EXPECT_NE(
      text(*e, "message").find("hello.width: 97 is over the limit of 96 (the server's --max-view-width)"),
      std::string::npos)
      << text(*e, "message");
  ASSERT_TRUE(c.join(srv.editor_token(), 96, 80));  // just at the limit
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.width, 96);
  EXPECT_EQ(f->header.height, 80);
  c.ack(f->header.frame);

  c.send(R"({"type":"view","seq":4,"width":96,"height":81})");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");
  EXPECT_EQ(e->at("re").to_number<int>(), 4);
  EXPECT_NE(
      text(*e, "message").find("view.height: 81 is over the limit of 80 (the server's --max-view-height)"),
      std::string::npos)
      << text(*e, "message");
  c.send(R"({"type":"view","seq":5,"width":200})");
  e = c.next_of_type("error");
  ASSERT_TRUE(e);
  EXPECT_NE(text(*e, "message").find("--max-view-width"), std::string::npos) << text(*e, "message");

  // Nothing changed: the next frame has the size of before; a view within works.
  c.send(R"({"type":"view","seq":6,"width":48,"height":40})");
  for (;;) {
    f = c.next_frame();
    ASSERT_TRUE(f);
    c.ack(f->header.frame);
    if (f->header.seq == 6) break;
    EXPECT_EQ(f->header.width, 96);
  }
  EXPECT_EQ(f->header.width, 48);
  EXPECT_EQ(f->header.height, 40);
  EXPECT_TRUE(served(other, 10));
}

TEST(Limits, TheDefaultViewIsCutToTheViewLimit) {
  tiny_site site;
  test_server srv(site, [](server_options& o) {
    o.max_view_width = 40;
    o.max_view_height = 30;
  });
  ws_client c(srv.port());
  c.send(R"({"type":"hello","protocol":1,"session":"lobby","token":")" + srv.viewer_token() + "\"}");
  ASSERT_TRUE(c.next_of_type("welcome"));
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.width, 40);  // the test server's default view is 64x48
  EXPECT_EQ(f->header.height, 30);
}

TEST(Limits, AClientGetsMaxUnackedFramesThenWaitsForAnAck) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.max_unacked_frames = 3; });
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  ws_client c(srv.port());
  ASSERT_TRUE(c.join(srv.editor_token()));
  // Turning keeps the view changing, so there is always a newer frame to send.
  c.send(R"({"type":"keys","down":["KeyL"]})");
  for (std::uint32_t n = 1; n <= 3; ++n) {
    auto f = c.next_frame();
    ASSERT_TRUE(f) << "frame " << n << " of the 3 allowed un-acked";
    EXPECT_EQ(f->header.frame, n);
  }
  // A fourth may not come before an ack. (Waiting can only miss a wrong
  // frame on a slow machine, never fail a right server.)
  EXPECT_FALSE(c.next_frame(700ms)) << "a fourth frame came with three un-acked";
  EXPECT_TRUE(served(other, 10));  // the other client is not held up
  // Once acked, frames come again; from then on the window is what the acks
  // measured (docs/protocol.md "Frames"), here a slow client's: small.
  c.ack(3);
  auto f = c.next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->header.frame, 4u);
  c.send(R"({"type":"keys","down":[]})");
}

TEST(Limits, AnUploadOfMaxUploadBytesIsStoredOneByteMoreIs413) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.max_upload_bytes = 300; });
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  std::string obj = triangles_obj(1);
  obj += "# " + std::string(300 - obj.size() - 3, 'x') + "\n";
  ASSERT_EQ(obj.size(), 300u);
  const auto at_limit = upload(srv.port(), "at.obj", obj, srv.editor_token());
  EXPECT_EQ(at_limit.status, 201) << at_limit.body;
  const auto over = upload(srv.port(), "over.obj", obj + "\n", srv.editor_token());
  EXPECT_EQ(over.status, 413) << over.body;
  EXPECT_EQ(error_code(over), "too_large");
  EXPECT_NE(over.body.find("at most 300 bytes (the server's --max-upload-bytes)"), std::string::npos)
      << over.body;
  EXPECT_FALSE(fs::exists(site.levels() / "assets" / "uploads" / "over.obj"));
  EXPECT_TRUE(served(other, 10));
}

TEST(Limits, AnAssetOverMaxAssetTrianglesIsRefusedInEditsAndUploads) {
  tiny_site site;  // its cube has 12 triangles
  site.dir.write("levels/t12.obj", triangles_obj(12));
  site.dir.write("levels/t13.obj", triangles_obj(13));
  test_server srv(site, [](server_options& o) { o.max_asset_triangles = 12; });
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());

  a.edit(R"({"op":"add_model","asset":"t12.obj"})", 1);
  EXPECT_TRUE(a.next("applied"));
  a.edit(R"({"op":"add_model","asset":"t13.obj"})", 2);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "asset_error");
  EXPECT_EQ(e->at("re").to_number<int>(), 2);
  EXPECT_NE(text(*e, "message")
                .find("13 triangles, over the limit of 12 triangles (the server's --max-asset-triangles)"),
            std::string::npos)
      << text(*e, "message");

  EXPECT_EQ(upload(srv.port(), "u12.obj", triangles_obj(12), srv.editor_token()).status, 201);
  const auto over = upload(srv.port(), "u13.obj", triangles_obj(13), srv.editor_token());
  EXPECT_EQ(over.status, 422) << over.body;
  EXPECT_EQ(error_code(over), "asset_error");
  EXPECT_NE(over.body.find("--max-asset-triangles"), std::string::npos) << over.body;
  EXPECT_TRUE(served(other, 10));
}

TEST(Limits, EditsAndLoadsOverMaxLevelTrianglesAreTooLarge) {
  tiny_site site;  // one cube: 12 triangles
  site.dir.write("levels/three.json", cubes_level(3));
  site.dir.write("levels/four.json", cubes_level(4));
  test_server srv(site, [](server_options& o) { o.max_level_triangles = 36; });
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());

  a.edit(R"({"op":"add_model","asset":"cube.obj","position":[2,0,0]})", 1);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"add_model","asset":"cube.obj","position":[4,0,0]})", 2);
  ASSERT_TRUE(a.next("applied"));  // 36: at the limit
  a.edit(R"({"op":"add_model","asset":"cube.obj","position":[6,0,0]})", 3);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "too_large");
  EXPECT_EQ(e->at("re").to_number<int>(), 3);
  EXPECT_NE(text(*e, "message")
                .find("add_model: the level would hold 48 triangles, over the limit of 36 (the server's "
                      "--max-level-triangles)"),
            std::string::npos)
      << text(*e, "message");

  // An undo that would put triangles back over the limit is refused too.
  peer b(srv.port());
  ASSERT_FALSE(b.join(srv.editor_token(), "Bob").empty());
  a.edit(R"({"op":"remove_model","id":"m1"})", 4);
  ASSERT_TRUE(a.next("applied"));
  b.edit(R"({"op":"add_model","asset":"cube.obj","position":[6,0,0]})", 1);
  ASSERT_TRUE(b.next("applied"));
  ASSERT_TRUE(a.next("applied"));  // Bob's
  a.edit(R"({"op":"undo"})", 5);
  e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "too_large");
  EXPECT_NE(text(*e, "message").find("--max-level-triangles"), std::string::npos) << text(*e, "message");

  a.edit(R"({"op":"load_level","level":"four"})", 6);
  e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "too_large");
  EXPECT_NE(text(*e, "message").find("48 triangles, over the limit of 36"), std::string::npos)
      << text(*e, "message");
  EXPECT_NE(text(*e, "message").find("--max-level-triangles"), std::string::npos);
  a.edit(R"({"op":"load_level","level":"three"})", 7);
  auto loaded = a.next("applied");
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->at("op").at("scene").at("models").as_array().size(), 3u);

  // A new session on a level over the limit is refused; one at it is made.
  const auto refused =
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"four"})", srv.admin_token());
  EXPECT_EQ(refused.status, 422) << refused.body;
  EXPECT_EQ(error_code(refused), "too_large");
  EXPECT_NE(refused.body.find("--max-level-triangles"), std::string::npos) << refused.body;
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions", R"({"level":"three"})", srv.admin_token()).status,
            201);
  EXPECT_TRUE(served(other, 10));
}

TEST(Limits, AStartLevelOverMaxLevelTrianglesIsRefused) {
  tiny_site site;
  site.dir.write("levels/four.json", cubes_level(4));
  try {
    test_server srv(site, [](server_options& o) {
      o.level = "four";
      o.max_level_triangles = 36;
    });
    ADD_FAILURE() << "the server started on a level over its triangle limit";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(
        std::string(e.what()).find("four.json: the level would hold 48 triangles, over the limit of 36"),
        std::string::npos)
        << e.what();
  }
  test_server at_limit(site, [](server_options& o) {
    o.level = "four";
    o.max_level_triangles = 48;
  });
  ws_client c(at_limit.port());
  ASSERT_TRUE(c.join(at_limit.editor_token()));
  EXPECT_TRUE(c.next_frame());
}

TEST(Limits, OptionsOutOfRangeAreRefusedAtStart) {
  tiny_site site;
  const std::pair<std::function<void(server_options&)>, const char*> cases[] = {
      {[](server_options& o) { o.max_message_bytes = 10; }, "--max-message-bytes"},
      {[](server_options& o) { o.max_view_width = 4000; }, "--max-view-width"},
      {[](server_options& o) { o.max_view_height = 8; }, "--max-view-height"},
      {[](server_options& o) { o.max_unacked_frames = 0; }, "--max-unacked-frames"},
      {[](server_options& o) { o.max_upload_bytes = 0; }, "--max-upload-bytes"},
      {[](server_options& o) { o.max_asset_triangles = 0; }, "--max-asset-triangles"},
      {[](server_options& o) { o.max_level_triangles = 0; }, "--max-level-triangles"},
  };
  for (const auto& [adjust, name] : cases) {
    try {
      test_server srv(site, adjust);
      ADD_FAILURE() << name << " out of range was taken";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace roomcast::server
