// GET /api/assets/thumbnail over real sockets: a PNG of the thumbnail size
// drawn by the server's renderer, kept until the file is replaced, and every
// bad request refused with a clear error.

#include <gtest/gtest.h>

#include <boost/json/parse.hpp>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>

#include "level/asset_thumbnail.hpp"
#include "renderer/image_io.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

using test::http_call;
using test::test_server;
using test::tiny_site;

test::http_reply thumbnail(const test_server& srv, const std::string& path, const std::string& token) {
  return http_call(srv.port(), "GET", "/api/assets/thumbnail?path=" + path, "", token);
}

render::image decoded(const test::http_reply& r) {
  auto img =
      render::decode_png(std::span(reinterpret_cast<const std::uint8_t*>(r.body.data()), r.body.size()));
  EXPECT_TRUE(img) << img.message();
  return img ? *img : render::image{};
}

// The share of pixels that differ from the top-left one (the background).
double covered(const render::image& img) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (std::memcmp(img.pixel(x, y), img.pixel(0, 0), 3) != 0) ++n;
  return double(n) / double(img.pixel_count());
}

std::string triangle_obj(double top) {
  return "v -1 0 0\nv 1 0 0\nv 0 " + std::to_string(top) + " 0\nf 1 2 3\n";
}

TEST(Thumbnail, AModelIsAPngOfTheThumbnailSizeShowingTheModel) {
  tiny_site site;
  test_server srv(site);
  const auto r = thumbnail(srv, "cube.obj", srv.viewer_token());
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "image/png");
  EXPECT_EQ(r.field("x-triangles"), "12");
  EXPECT_FALSE(r.field("etag").empty());
  EXPECT_NE(r.field("server-timing").find("draw;dur="), std::string::npos) << r.field("server-timing");
  const render::image img = decoded(r);
  EXPECT_EQ(img.width, level::thumbnail_size);
  EXPECT_EQ(img.height, level::thumbnail_size);
  // The bare-model camera frames the cube: it fills a good part of the picture.
  EXPECT_GT(covered(img), 0.1);
  EXPECT_LT(covered(img), 0.9);
  // The listing now knows its triangles, and every file's size.
  const auto list = http_call(srv.port(), "GET", "/api/assets", "", srv.viewer_token());
  const auto json = boost::json::parse(list.body);
  EXPECT_EQ(json.at("triangles").at("cube.obj").as_int64(), 12);
  EXPECT_EQ(json.at("bytes").at("cube.obj").as_int64(),
            std::int64_t(std::filesystem::file_size(site.levels() / "cube.obj")));
}

TEST(Thumbnail, KeptUntilTheFileIsReplacedThenDrawnAgain) {
  tiny_site site;
  test_server srv(site);
  ASSERT_EQ(
      http_call(srv.port(), "POST", "/api/assets?name=t.obj", triangle_obj(0.2), srv.editor_token()).status,
      201);
  const auto first = thumbnail(srv, "assets/uploads/t.obj", srv.editor_token());
  ASSERT_EQ(first.status, 200) << first.body;
  const auto again = thumbnail(srv, "assets/uploads/t.obj", srv.viewer_token());
  EXPECT_EQ(again.body, first.body);
  EXPECT_EQ(again.field("etag"), first.field("etag"));
  // Kept, not drawn again: the same record of how it was made.
  EXPECT_EQ(again.field("server-timing"), first.field("server-timing"));
  ASSERT_EQ(
      http_call(srv.port(), "PUT", "/api/assets?name=t.obj", triangle_obj(3.0), srv.editor_token()).status,
      200);
  const auto replaced = thumbnail(srv, "assets/uploads/t.obj", srv.viewer_token());
  ASSERT_EQ(replaced.status, 200) << replaced.body;
  EXPECT_NE(replaced.body, first.body);
  EXPECT_NE(replaced.field("etag"), first.field("etag"));
  EXPECT_EQ(decoded(replaced).width, level::thumbnail_size);
}

TEST(Thumbnail, AnImageIsScaledDownIntoTheSquare) {
  tiny_site site;
  render::image wide(400, 100);
  for (std::size_t i = 0; i < wide.rgba.size(); ++i) wide.rgba[i] = (i % 4 == 0 || i % 4 == 3) ? 255 : 0;
  auto png = render::encode_png(wide);
  ASSERT_TRUE(png && render::write_file(site.levels() / "red.png", *png));
  test_server srv(site);
  const auto r = thumbnail(srv, "red.png", srv.viewer_token());
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_TRUE(r.field("x-triangles").empty());
  const render::image img = decoded(r);
  ASSERT_EQ(img.width, level::thumbnail_size);
  // 400x100 fits as 128x32, centred: red in the middle row, background at the top.
  EXPECT_EQ(img.pixel(64, 64)[0], 255);
  EXPECT_EQ(img.pixel(64, 64)[1], 0);
  EXPECT_NE(img.pixel(64, 10)[0], 255);
}

TEST(Thumbnail, BadRequestsAreRefusedCleanly) {
  tiny_site site;
  site.dir.write("levels/broken.obj", "v 0 0 0\nf 1 2 9\n");
  site.dir.write("levels/broken.glb", "glTF but not really");
  site.dir.write("levels/notes.txt", "hello");
  site.dir.write("outside.obj", triangle_obj(1));
  test_server srv(site);
  const auto code = [](const test::http_reply& r) {
    return std::string(boost::json::parse(r.body).at("error").at("code").as_string());
  };
  for (const char* broken : {"broken.obj", "broken.glb"}) {
    const auto r = thumbnail(srv, broken, srv.viewer_token());
    EXPECT_EQ(r.status, 422) << r.body;
    EXPECT_EQ(code(r), "asset_error");
    EXPECT_NE(r.body.find(broken), std::string::npos) << r.body;
  }
  for (const char* bad :
       {"../outside.obj", "%2e%2e/outside.obj", "/etc/passwd.png", "notes.txt", ".hidden.obj"}) {
    const auto r = thumbnail(srv, bad, srv.viewer_token());
    EXPECT_EQ(r.status, 400) << bad << ": " << r.body;
    EXPECT_EQ(code(r), "invalid_argument") << bad;
  }
  EXPECT_EQ(thumbnail(srv, "none.obj", srv.viewer_token()).status, 404);
  EXPECT_EQ(http_call(srv.port(), "GET", "/api/assets/thumbnail", "", srv.viewer_token()).status, 400);
  // No token, a wrong one, or one in the query: 401.
  EXPECT_EQ(thumbnail(srv, "cube.obj", "").status, 401);
  EXPECT_EQ(thumbnail(srv, "cube.obj", "nope").status, 401);
  EXPECT_EQ(thumbnail(srv, "cube.obj&token=" + srv.viewer_token(), "").status, 401);
  // The server goes on: the good model still draws.
  EXPECT_EQ(thumbnail(srv, "cube.obj", srv.viewer_token()).status, 200);
}

}  // namespace
}  // namespace roomcast::server
