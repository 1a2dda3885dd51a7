// Walking and flying through a real server: walls stop a walker and not a
// flyer, turning flying off inside a wall lands on a free spot, a model put
// onto someone pushes them out, and collide: false lets one walk through.

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::peer;
using test::test_server;
using test::text;

// An OBJ of the box from lo to hi.
std::string box_obj(double x0, double y0, double z0, double x1, double y1, double z1) {
  std::string s;
  for (int i = 0; i < 8; ++i)
    s += "v " + std::to_string(i & 1 ? x1 : x0) + " " + std::to_string(i & 2 ? y1 : y0) + " " +
         std::to_string(i & 4 ? z1 : z0) + "\n";
  return s + "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
}

// A floor 10 m square, a 0.2 m wall across it at z = -1.2..-1 (model m2), a
// unit crate to add; the spawn 3 m in front of the wall, facing it.
struct walled_site {
  test::temp_dir dir;
  walled_site() {
    dir.write("levels/floor.obj", box_obj(-5, -0.2, -5, 5, 0, 5));
    dir.write("levels/wall.obj", box_obj(-5, 0, -1.2, 5, 3, -1));
    dir.write("levels/crate.obj", box_obj(-0.5, 0, -0.5, 0.5, 1, 0.5));
    dir.write("levels/default.json", R"({"format":"roomcast-level","version":1,"name":"walled",
      "models":[{"id":"m1","asset":"floor.obj","pivot":"origin"},
                {"id":"m2","asset":"wall.obj","pivot":"origin"}],
      "lights":[{"id":"l1","position":[0,2.5,1],"power":6}],"ambient":0.3,
      "spawn":{"position":[0,1.7,2],"yaw":0,"pitch":0}})");
    dir.write("web/index.html", "<!doctype html><title>roomcast</title>\n");
  }
  std::filesystem::path levels() const { return dir.path() / "levels"; }
  std::filesystem::path web() const { return dir.path() / "web"; }
};

// The walled site's server with Ann joined as an editor.
struct walled_session : ::testing::Test {
  walled_site site;
  test_server srv{site.levels(), site.web()};
  peer a{srv.port()};
  std::string id = a.join(srv.editor_token(), "Ann");
};

// `who`'s entry in the newest presence `p` has seen once things settled.
json::object settled_presence(peer& p, const std::string& who) {
  p.settled_frame(700ms);
  json::object found;
  for (const json::object& o : p.skipped)
    if (text(o, "type") == "presence")
      for (const json::value& e : o.at("participants").as_array())
        if (text(e.as_object(), "id") == who) found = e.as_object();
  p.skipped.clear();
  return found;
}

double coord(const json::object& entry, int i) {
  return entry.at("camera").at("position").as_array()[std::size_t(i)].to_number<double>();
}

// Holds `keys` for `for_time`, refreshing the held set as a page does.
void hold(peer& p, const json::array& keys, std::chrono::milliseconds for_time) {
  const auto end = std::chrono::steady_clock::now() + for_time;
  while (std::chrono::steady_clock::now() < end) {
    p.send(json::object{{"type", "keys"}, {"down", keys}});
    std::this_thread::sleep_for(200ms);
  }
  p.send(json::object{{"type", "keys"}, {"down", json::array{}}});
}

using Walking = walled_session;

TEST_F(Walking, AWallStopsAWalkerAndAFlyerPassesIt) {
  ASSERT_FALSE(id.empty());
  EXPECT_EQ(text(a.welcome, "mode"), "walk");

  hold(a, {"KeyW", "ShiftLeft"}, 1500ms);  // 6 m/s toward a wall 3 m off
  json::object me = settled_presence(a, id);
  ASSERT_FALSE(me.empty());
  EXPECT_EQ(text(me, "mode"), "walk");
  EXPECT_GT(coord(me, 2), -1 + 0.2);  // the capsule's 0.25 m radius short of the wall
  EXPECT_LT(coord(me, 2), -1 + 0.3);
  EXPECT_NEAR(coord(me, 1), 1.7, 0.02);

  a.send(json::object{{"type", "mode"}, {"mode", "fly"}});
  hold(a, {"KeyW"}, 1000ms);
  me = settled_presence(a, id);
  EXPECT_EQ(text(me, "mode"), "fly");
  EXPECT_LT(coord(me, 2), -1.5);

  // Inside the wall, flying off: out to the nearest free spot.
  a.send(json::object{{"type", "set_camera"}, {"position", json::array{0, 1.7, -1.05}}});
  a.send(json::object{{"type", "mode"}, {"mode", "walk"}});
  me = settled_presence(a, id);
  EXPECT_EQ(text(me, "mode"), "walk");
  const double z = coord(me, 2);
  EXPECT_TRUE(z >= -1 + 0.25 - 0.01 || z <= -1.2 - 0.25 + 0.01) << z;
  EXPECT_LT(std::abs(z + 1.1), 0.6);

  // The mode survives a resume.
  a.send(json::object{{"type", "mode"}, {"mode", "fly"}});
  settled_presence(a, id);
  const std::string resume = text(a.welcome, "resume");
  a.close();
  peer back(srv.port());
  ASSERT_EQ(back.join(srv.editor_token(), "Ann", "lobby", resume), id);
  EXPECT_EQ(text(back.welcome, "mode"), "fly");
}

TEST_F(Walking, AModelPutOntoAWalkerPushesThemOutAndCollideFalseIsWalkedThrough) {
  ASSERT_FALSE(id.empty());
  settled_presence(a, id);

  a.edit(R"({"op":"add_model","asset":"crate.obj","position":[0,0,2]})", 1);
  ASSERT_TRUE(a.next("applied"));
  json::object me = settled_presence(a, id);
  ASSERT_FALSE(me.empty());
  const double off = std::hypot(coord(me, 0), coord(me, 2) - 2);
  EXPECT_GE(off, 0.5 + 0.25 - 0.01) << "pushed out of the crate (half 0.5 m) by the capsule's radius";
  EXPECT_LT(off, 1.5);

  a.edit(R"({"op":"update_model","id":"m2","collide":false})", 2);
  ASSERT_TRUE(a.next("applied"));
  a.send(json::object{{"type", "set_camera"}, {"position", json::array{0, 1.7, 0}}, {"yaw", 0}});
  hold(a, {"KeyW"}, 1200ms);
  me = settled_presence(a, id);
  EXPECT_LT(coord(me, 2), -1.5) << "walked through the wall that does not collide";

  a.send(json::object{{"type", "edit"}, {"op", "undo"}, {"seq", 3}});
  auto undone = a.next("applied");
  ASSERT_TRUE(undone);
  peer b(srv.port());
  ASSERT_FALSE(b.join(srv.editor_token(), "Bob").empty());
  EXPECT_EQ(b.welcome.at("scene").at("models").as_array()[1].at("collide"), true);
  // Back on the near side, the wall stops a walker again.
  a.send(json::object{{"type", "set_camera"}, {"position", json::array{0, 1.7, 0}}, {"yaw", 0}});
  hold(a, {"KeyW"}, 1200ms);
  me = settled_presence(a, id);
  EXPECT_GT(coord(me, 2), -1 + 0.2);
}

}  // namespace
}  // namespace roomcast::server
