// Handles and light markers over real WebSockets: drawn only in the selecting
// editor's frames, and picked through the frame's id buffer.

#include <gtest/gtest.h>

#include <cmath>

#include <boost/json.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include "renderer/handles.hpp"
#include "renderer/image.hpp"
#include "renderer/transform.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;

constexpr int view_w = 256, view_h = 192;
const render::camera eye{{0.0f, 0.5f, 3.0f}, 0.0f, 0.0f};  // tiny_site's spawn

// Where the frame shows world point `p` (the level's fov is 60 degrees).
std::pair<int, int> pixel_of(const glm::dvec3& p) {
  const glm::dvec4 c = render::projection_matrix(60.0, double(view_w) / view_h) * render::view_matrix(eye) *
                       glm::dvec4(p, 1.0);
  return {int((c.x / c.w * 0.5 + 0.5) * view_w), int((0.5 - c.y / c.w * 0.5) * view_h)};
}

// Pixels where green clearly leads: only the Y handle is that green in this scene.
int green_pixels(const render::image& img) {
  int n = 0;
  for (std::size_t i = 0; i < img.rgba.size(); i += 4)
    n += int(img.rgba[i + 1]) - int(img.rgba[i]) > 80 && int(img.rgba[i + 1]) - int(img.rgba[i + 2]) > 80;
  return n;
}

void join_still(peer& p, const std::string& token, const std::string& name) {
  ASSERT_FALSE(p.join(token, name).empty());
  p.send(json::object{{"type", "mode"}, {"mode", "fly"}});
  p.send(
      json::object{{"type", "set_camera"}, {"position", json::array{0, 0.5, 3}}, {"yaw", 0}, {"pitch", 0}});
  p.send(json::object{{"type", "view"}, {"width", view_w}, {"height", view_h}});
}

json::object pick_at(peer& p, std::pair<int, int> px, int seq) {
  p.send(json::object{{"type", "pick"}, {"seq", seq}, {"x", px.first}, {"y", px.second}});
  auto picked = p.next("picked");
  return picked ? *picked : json::object{};
}

TEST(Handles, OnlyTheSelectorSeesThemAndAPickOnTheXArrowAnswersItsHandle) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  join_still(a, srv.editor_token(), "Ann");
  join_still(b, srv.editor_token(), "Bob");
  a.send(json::object{{"type", "handles"}, {"kind", "translate"}});
  b.send(json::object{{"type", "handles"}, {"kind", "translate"}});
  a.send(json::object{{"type", "select"}, {"seq", 1}, {"id", "m1"}});
  auto mine = a.settled_frame();
  auto theirs = b.settled_frame();
  ASSERT_TRUE(mine && theirs);
  ASSERT_EQ(mine->width, view_w);
  EXPECT_GT(green_pixels(*mine), 20);
  EXPECT_EQ(green_pixels(*theirs), 0);

  // A third of the way along the X arrow, which starts at the cube's origin.
  const double len = render::handle_length(eye, 60.0, glm::dvec3(0.0));
  const json::object picked = pick_at(a, pixel_of({len / 3, 0, 0}), 2);
  ASSERT_TRUE(picked.contains("object") && picked.at("object").is_object()) << json::serialize(picked);
  const json::object& o = picked.at("object").as_object();
  EXPECT_EQ(text(o, "kind"), "handle");
  EXPECT_EQ(text(o, "handle"), "translate");
  EXPECT_EQ(text(o, "axis"), "x");
  // The point of the axis nearest the pixel's ray: on the arrow, y and z 0.
  const json::array& at = picked.at("position").as_array();
  EXPECT_NEAR(at[0].to_number<double>(), len / 3, len / 10);
  EXPECT_NEAR(at[1].to_number<double>(), 0.0, 1e-9);
  EXPECT_NEAR(at[2].to_number<double>(), 0.0, 1e-9);
  // Bob has no handles there: his pick finds the cube.
  const json::object bobs = pick_at(b, pixel_of({len / 3, 0, 0}), 3);
  ASSERT_TRUE(bobs.at("object").is_object());
  EXPECT_EQ(text(bobs.at("object").as_object(), "id"), "m1");

  // Handles off: the frame loses them.
  a.send(json::object{{"type", "handles"}, {"kind", "none"}});
  auto off = a.settled_frame();
  ASSERT_TRUE(off);
  EXPECT_EQ(green_pixels(*off), 0);
  EXPECT_FALSE(a.skipped_a("error"));
}

TEST(Handles, ALightsMarkerIsPickedAsTheLight) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port());
  join_still(a, srv.editor_token(), "Ann");
  a.edit(R"({"op":"add_light","position":[-1,1,0],"power":2,"color":"#3050ff"})", 1);
  auto applied = a.next("applied");
  ASSERT_TRUE(applied);
  const std::string id = text(applied->at("op").as_object(), "id");
  a.settled_frame();
  // Without handles there is no marker: the pixel is background.
  const json::object bare = pick_at(a, pixel_of({-1, 1, 0}), 2);
  EXPECT_TRUE(bare.at("object").is_null()) << json::serialize(bare);

  a.send(json::object{{"type", "handles"}, {"kind", "rotate"}});
  a.settled_frame();
  const json::object picked = pick_at(a, pixel_of({-1, 1, 0}), 3);
  ASSERT_TRUE(picked.at("object").is_object()) << json::serialize(picked);
  EXPECT_EQ(text(picked.at("object").as_object(), "kind"), "light");
  EXPECT_EQ(text(picked.at("object").as_object(), "id"), id);

  // A selected light gets the translate handle, whatever the kind asked for.
  a.send(json::object{{"type", "select"}, {"seq", 4}, {"id", id}});
  a.settled_frame();
  const double len = render::handle_length(eye, 60.0, glm::dvec3(-1, 1, 0));
  const json::object handle = pick_at(a, pixel_of({-1, 1 + len / 2, 0}), 5);
  ASSERT_TRUE(handle.at("object").is_object()) << json::serialize(handle);
  EXPECT_EQ(text(handle.at("object").as_object(), "handle"), "translate");
  EXPECT_EQ(text(handle.at("object").as_object(), "axis"), "y");
}

TEST(Handles, ASelectionOfSeveralHasItsHandlesAtTheirMeanPositionAlongTheWorldAxes) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port());
  join_still(a, srv.editor_token(), "Ann");
  a.edit(R"({"op":"add_light","position":[1,1,0],"power":2})", 1);
  auto applied = a.next("applied");
  ASSERT_TRUE(applied);
  const std::string light = text(applied->at("op").as_object(), "id");
  a.send(json::object{{"type", "handles"}, {"kind", "translate"}});
  a.send(json::object{{"type", "select"}, {"seq", 2}, {"ids", json::array{"m1", light.c_str()}}});
  a.settled_frame();
  // The cube at the origin and the light at (1, 1, 0): the handles at (0.5, 0.5, 0).
  const glm::dvec3 centre(0.5, 0.5, 0.0);
  const double len = render::handle_length(eye, 60.0, centre);
  const json::object picked = pick_at(a, pixel_of(centre + glm::dvec3(len / 2, 0, 0)), 3);
  ASSERT_TRUE(picked.at("object").is_object()) << json::serialize(picked);
  const json::object& o = picked.at("object").as_object();
  EXPECT_EQ(text(o, "handle"), "translate");
  EXPECT_EQ(text(o, "axis"), "x");
  const json::array& at = o.at("centre").as_array();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(at[i].to_number<double>(), centre[i], 1e-6) << i;
  const json::array& x_axis = o.at("axes").as_array().at(0).as_array();
  EXPECT_EQ(x_axis[0].to_number<double>(), 1.0);
  // A group with a model in it gets the kind asked for, along the world axes.
  a.send(json::object{{"type", "handles"}, {"kind", "rotate"}});
  a.settled_frame();
  const json::object ring =
      pick_at(a, pixel_of(centre + len * glm::dvec3(std::cos(0.6), std::sin(0.6), 0)), 4);
  ASSERT_TRUE(ring.at("object").is_object()) << json::serialize(ring);
  EXPECT_EQ(text(ring.at("object").as_object(), "handle"), "rotate");
  EXPECT_EQ(text(ring.at("object").as_object(), "axis"), "z");
  const json::array& z_axis = ring.at("object").as_object().at("axes").as_array().at(2).as_array();
  EXPECT_EQ(z_axis[2].to_number<double>(), 1.0);
  EXPECT_FALSE(a.skipped_a("error"));
}

TEST(Handles, ABadKindIsRefusedAndViewersCannotHaveHandles) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), v(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  ASSERT_FALSE(v.join(srv.viewer_token(), "Vic").empty());
  a.send(json::object{{"type", "handles"}, {"seq", 1}, {"kind", "shear"}});
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_NE(text(*e, "message").find("handles.kind"), std::string::npos);
  v.send(json::object{{"type", "handles"}, {"seq", 2}, {"kind", "translate"}});
  auto f = v.next("error");
  ASSERT_TRUE(f);
  EXPECT_EQ(text(*f, "code"), "forbidden");
}

}  // namespace
}  // namespace roomcast::server
