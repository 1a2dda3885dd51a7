// Multi-selection over real WebSockets: presence lists every selected
// object, and others' frames outline every selected model.

#include <gtest/gtest.h>

#include <functional>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;

double redness(const render::image& img) {
  double sum = 0;
  for (std::size_t i = 0; i < img.rgba.size(); i += 4) sum += double(img.rgba[i]) - double(img.rgba[i + 1]);
  return sum / double(img.pixel_count());
}

// The presence entry of `id` in the first presence whose entry satisfies `want`.
std::optional<json::object> entry_until(peer& who, const std::string& id,
                                        const std::function<bool(const json::object&)>& want) {
  while (auto p = who.next("presence"))
    for (const json::value& e : p->at("participants").as_array())
      if (text(e.as_object(), "id") == id && want(e.as_object())) return e.as_object();
  return std::nullopt;
}

TEST(Selection, SeveralObjectsShowInPresenceAndAreAllOutlined) {
  tiny_site site;
  test_server srv(site);
  peer ann(srv.port()), bob(srv.port());
  const std::string ann_id = ann.join(srv.editor_token(), "Ann");  // red, the palette's first
  bob.join(srv.editor_token(), "Bob");
  ann.edit(R"({"op":"add_model","asset":"cube.obj","position":[-1.1,0,0],"pivot":"origin"})", 1);
  ASSERT_TRUE(bob.next("applied"));

  ann.send(json::object{{"type", "select"}, {"seq", 1}, {"id", "m1"}});
  auto one = entry_until(bob, ann_id, [](const json::object& e) { return e.at("selection") == "m1"; });
  ASSERT_TRUE(one);
  EXPECT_EQ(one->at("selections"), (json::array{"m1"}));
  auto frame_one = bob.settled_frame();

  ann.send(json::object{{"type", "select"}, {"seq", 2}, {"ids", {"m2", "m1", "l1"}}});
  auto all = entry_until(bob, ann_id,
                         [](const json::object& e) { return e.at("selections").as_array().size() == 3; });
  ASSERT_TRUE(all);
  EXPECT_EQ(all->at("selection"), "m2");
  EXPECT_EQ(all->at("selections"), (json::array{"m2", "m1", "l1"}));
  auto frame_all = bob.settled_frame();
  ASSERT_TRUE(frame_one && frame_all);
  EXPECT_GT(redness(*frame_all), redness(*frame_one) + 1)
      << redness(*frame_one) << " -> " << redness(*frame_all);

  // An unknown id changes nothing; removing a selected object deselects it alone.
  ann.send(json::object{{"type", "select"}, {"seq", 3}, {"ids", {"m1", "m9"}}});
  auto e = ann.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "not_found");
  EXPECT_EQ(text(*e, "message"), "select: no object \"m9\"");
  bob.edit(R"({"op":"remove_model","id":"m2"})", 1);
  auto left = entry_until(bob, ann_id,
                          [](const json::object& e) { return e.at("selections").as_array().size() == 2; });
  ASSERT_TRUE(left);
  EXPECT_EQ(left->at("selection"), "m1");
  EXPECT_EQ(left->at("selections"), (json::array{"m1", "l1"}));

  ann.send(json::object{{"type", "select"}, {"seq", 4}, {"ids", json::array{}}});
  auto none = entry_until(bob, ann_id, [](const json::object& e) { return e.at("selection").is_null(); });
  ASSERT_TRUE(none);
  EXPECT_EQ(none->at("selections"), json::array{});
}

}  // namespace
}  // namespace roomcast::server
