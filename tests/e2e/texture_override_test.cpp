// A model's texture override over real WebSockets: set by an edit op, seen in
// the other client's frames, taken off by undo, and refused with a clear
// error when the image cannot be had.

#include <gtest/gtest.h>

#include <string>
#include <tuple>

#include "codecs/image_encoders.hpp"
#include "renderer/image.hpp"
#include "renderer/image_io.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;

// A panel with texture coordinates filling most of the view from the tiny
// site's spawn, and a black image to put on it.
void write_panel_and_image(const tiny_site& site) {
  site.dir.write("levels/panel.obj",
                 "v -3 -2 0\nv 3 -2 0\nv 3 3 0\nv -3 3 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
                 "f 1/1/1 2/2/1 3/3/1 4/4/1\n");
  render::image black(4, 4);
  for (std::size_t i = 0; i < black.rgba.size(); ++i) black.rgba[i] = i % 4 == 3 ? 255 : 0;
  auto png = render::encode_png(black);
  ASSERT_TRUE(png.ok()) << png.message();
  ASSERT_TRUE(render::write_file(site.levels() / "black.png", *png).ok());
  site.dir.write("levels/broken.png", "not a PNG");
}

TEST(TextureOverride, SetByEditDarkensTheOtherClientsFrameAndUndoTakesItOff) {
  tiny_site site;
  write_panel_and_image(site);
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.viewer_token(), "Vi");
  a.edit(R"({"op":"add_model","asset":"panel.obj","position":[0,0,1],"color":"#ffffff"})", 1);
  ASSERT_TRUE(a.next("applied"));
  ASSERT_TRUE(b.next("applied"));
  const double plain = b.settled_brightness();

  a.edit(R"({"op":"update_model","id":"m2","texture":"black.png"})", 2);
  auto set = b.next("applied");
  ASSERT_TRUE(set);
  EXPECT_EQ(text(set->at("op").as_object(), "texture"), "black.png");
  const double textured = b.settled_brightness();
  EXPECT_LT(textured, plain - 20) << "plain " << plain << ", textured " << textured;

  // A newcomer's scene has the override.
  peer c(srv.port());
  c.join(srv.viewer_token(), "Cy");
  EXPECT_EQ(c.welcome.at("scene").at("models").as_array().at(1).at("texture"), "black.png");

  a.edit(R"({"op":"undo"})", 3);
  auto undo = b.next("applied");
  ASSERT_TRUE(undo);
  EXPECT_TRUE(undo->at("op").at("texture").is_null());
  const double after = b.settled_brightness();
  EXPECT_NEAR(after, plain, 1.0) << "plain " << plain << ", after undo " << after;
}

TEST(TextureOverride, AnImageThatCannotBeHadIsRefusedAndChangesNothing) {
  tiny_site site;
  write_panel_and_image(site);
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  // The texture field as sent, the code and how the message starts.
  const std::tuple<const char*, const char*, const char*> cases[] = {
      {"7", "invalid_argument", "texture: expected a path to a .png, .jpg or .jpeg image"},
      {R"("panel.obj")", "invalid_argument", "texture: expected a path to a .png, .jpg or .jpeg image"},
      {R"("../black.png")", "invalid_argument", "texture: \"../black.png\" leaves the levels folder"},
      {R"("gone.png")", "asset_error", "texture: gone.png"},
      {R"("broken.png")", "asset_error", "texture: broken.png"},
  };
  int seq = 1;
  for (const auto& [texture, code, message] : cases) {
    a.edit(std::string(R"({"op":"update_model","id":"m1","texture":)") + texture + "}", seq++);
    auto e = a.next("error");
    ASSERT_TRUE(e) << texture;
    EXPECT_EQ(text(*e, "code"), code) << texture;
    EXPECT_EQ(text(*e, "message").rfind(message, 0), 0u) << texture << ": " << text(*e, "message");
  }
  peer c(srv.port());
  c.join(srv.viewer_token(), "Cy");
  EXPECT_FALSE(c.welcome.at("scene").at("models").as_array().at(0).as_object().contains("texture"));
}

}  // namespace
}  // namespace roomcast::server
