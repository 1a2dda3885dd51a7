// Groups, hiding and freezing over real WebSockets (docs/protocol.md
// "Groups, hiding and freezing"): the group op applied to everyone, undone
// in one step and replayed from the journal after kill -9; hide leaves
// objects out of this client's frames only; a pick passes through a frozen
// object to what is behind it, for everyone.

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/scene_model.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/e2e/two_editors.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using test::peer;
using test::scene_now;
using test::text;

// The mean difference of two frames' channels (0..255); 255 when their sizes differ.
double difference(const render::image& a, const render::image& b) {
  if (a.width != b.width || a.height != b.height) return 255;
  double sum = 0;
  for (std::size_t i = 0; i < a.rgba.size(); i += 4)
    for (std::size_t c = 0; c < 3; ++c) sum += std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c]));
  return sum / (3.0 * double(a.pixel_count()));
}

class Groups : public test::two_editors {
 protected:
  // What `p` picks at the centre of its 64x48 view: the object's id, or "".
  static std::string picked_id(peer& p, int seq, json::value* position = nullptr) {
    p.send(json::object{{"type", "pick"}, {"seq", seq}, {"x", 32}, {"y", 24}});
    auto picked = p.next("picked");
    if (!picked) return "no answer";
    if (position) *position = picked->at("position");
    const json::value& o = picked->at("object");
    return o.is_object() ? text(o.as_object(), "id") : "";
  }
};

TEST_F(Groups, GroupPutsObjectsInOneGroupForEveryoneAndOneUndoTakesThemOut) {
  ASSERT_EQ(refusal(R"({"op":"add_model","asset":"cube.obj","position":[2,0,0]})", 1), "");
  const json::value before = scene_now(srv.port(), srv.viewer_token());
  ann.edit(R"({"op":"group","ids":["m1","m2","l1"],"group":"Table"})", 2);
  auto applied = bob.next("applied");  // Bob's copy of the add first, then the group
  while (applied && text(applied->at("op").as_object(), "op") != "group") applied = bob.next("applied");
  ASSERT_TRUE(applied);
  const json::object& op = applied->at("op").as_object();
  EXPECT_EQ(op, json::parse(R"({"op":"group","ids":["m1","m2","l1"],"group":"Table"})").as_object());
  const json::value grouped = scene_now(srv.port(), srv.viewer_token());
  EXPECT_EQ(grouped.at("models").at(0).at("group"), json::value("Table"));
  EXPECT_EQ(grouped.at("models").at(1).at("group"), json::value("Table"));
  EXPECT_EQ(grouped.at("lights").at(0).at("group"), json::value("Table"));
  json::object want = before.as_object();
  test::apply(want, op);
  EXPECT_EQ(grouped, json::value(want));

  // Ungrouping one; then one undo each puts them back as they were.
  ASSERT_EQ(refusal(R"({"op":"group","ids":["m2"],"group":""})", 3), "");
  EXPECT_FALSE(scene_now(srv.port(), srv.viewer_token()).at("models").at(1).as_object().contains("group"));
  ASSERT_EQ(refusal(R"({"op":"undo"})", 4), "");
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), grouped);
  ASSERT_EQ(refusal(R"({"op":"undo"})", 5), "");
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), before);

  // Refused whole, naming what is wrong.
  EXPECT_EQ(refusal(R"({"op":"group","ids":["m1","m9"],"group":"T"})", 6), "ids: no object \"m9\"");
  EXPECT_EQ(refusal(R"({"op":"group","ids":"m1","group":"T"})", 7),
            "ids: expected an array of 1..1000 object ids");
  EXPECT_EQ(refusal(R"({"op":"update_model","id":"m1","frozen":"yes"})", 8),
            "frozen: expected true or false");
  // An object another participant holds an edit lock on is not grouped.
  bob.send(json::object{{"type", "lock"}, {"seq", 1}, {"ids", json::array{"m2"}}});
  const auto bob_holds = [&](const json::object& presence) {
    for (const json::value& p : presence.at("participants").as_array())
      if (const json::value* locks = p.as_object().if_contains("locks");
          p.at("id") == json::value(bob_id) && locks && locks->is_array() && !locks->as_array().empty())
        return true;
    return false;
  };
  for (auto p = ann.next("presence"); p && !bob_holds(*p);) p = ann.next("presence");
  EXPECT_EQ(refusal(R"({"op":"group","ids":["m1","m2"],"group":"T"})", 9), "m2 is being edited by Bob");
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), before);
}

TEST_F(Groups, HideLeavesObjectsOutOfThisClientsFramesOnly) {
  const auto ann_before = ann.settled_frame();
  const auto bob_before = bob.settled_frame();
  ASSERT_TRUE(ann_before && bob_before);
  ann.send(json::object{{"type", "hide"}, {"seq", 1}, {"ids", json::array{"m1"}}});
  const auto ann_hidden = ann.settled_frame();
  const auto bob_after = bob.settled_frame();
  ASSERT_TRUE(ann_hidden && bob_after);
  // The cube fills the middle of the view: gone from Ann's frame, still in Bob's.
  EXPECT_GT(difference(*ann_before, *ann_hidden), 2.0);
  EXPECT_LT(difference(*bob_before, *bob_after), 1.0);
  // Nothing in the level changed, and a pick passes through the hidden cube.
  EXPECT_EQ(picked_id(ann, 2), "");
  EXPECT_EQ(picked_id(bob, 3), "m1");
  EXPECT_FALSE(scene_now(srv.port(), srv.viewer_token()).at("models").at(0).as_object().contains("frozen"));

  ann.send(json::object{{"type", "hide"}, {"seq", 4}, {"ids", json::array{}}});
  const auto ann_shown = ann.settled_frame();
  ASSERT_TRUE(ann_shown);
  EXPECT_LT(difference(*ann_before, *ann_shown), 1.0);

  ann.send(json::object{{"type", "hide"}, {"seq", 5}, {"ids", json::array{"m1", 7}}});
  auto refused = ann.next("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ(text(*refused, "code"), "invalid_argument");
  EXPECT_EQ(text(*refused, "message"),
            "hide.ids: must be an array of at most 1000 non-empty strings of at most 64 bytes");
}

TEST_F(Groups, APickPassesThroughAFrozenObjectToWhatIsBehindForEveryone) {
  // A bigger cube behind the first, on the same line of sight.
  ASSERT_EQ(refusal(R"({"op":"add_model","asset":"cube.obj","position":[0,-1,-3],"scale":3})", 1), "");
  ann.settled_frame();
  bob.settled_frame();
  json::value front, behind;
  EXPECT_EQ(picked_id(ann, 2, &front), "m1");
  ASSERT_EQ(refusal(R"({"op":"update_model","id":"m1","frozen":true})", 3), "");
  ann.settled_frame();
  bob.settled_frame();
  EXPECT_EQ(picked_id(ann, 4, &behind), "m2");
  EXPECT_EQ(picked_id(bob, 5), "m2");
  // The point picked is on the cube behind, further away than the first.
  ASSERT_TRUE(front.is_array() && behind.is_array());
  EXPECT_LT(behind.at(2).to_number<double>(), front.at(2).to_number<double>() - 1.0);
  // Still drawn: Bob's frame shows the frozen cube as before.
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()).at("models").at(0).at("frozen"), json::value(true));
  ASSERT_EQ(refusal(R"({"op":"undo"})", 6), "");
  ann.settled_frame();
  EXPECT_EQ(picked_id(ann, 7), "m1");
}

// The group op and frozen survive a kill -9: the journal replays them.
TEST(GroupsRecovery, GroupAndFreezeReplayAfterKillNine) {
  test::killable_server k;
  peer ann(k.srv->port());
  ASSERT_FALSE(ann.join(k.srv->editor_token(), "Ann").empty());
  json::object scene = ann.welcome.at("scene").as_object();
  int seq = 0;
  test::apply_all(
      ann, scene,
      {R"({"op":"add_model","asset":"cube.obj","position":[2,0,0]})",
       R"({"op":"group","ids":["m1","m2","l1"],"group":"Table"})",
       R"({"op":"group","ids":["l1"],"group":""})", R"({"op":"update_model","id":"m2","frozen":true})",
       R"({"op":"undo"})", R"({"op":"update_model","id":"m1","frozen":true})"},
      seq);
  const std::string token = k.kill_and_restart();
  peer after(k.srv->port());
  ASSERT_FALSE(after.join(token, "After").empty()) << k.srv->log();
  EXPECT_EQ(after.welcome.at("scene"), json::value(scene));
  const json::value& models = after.welcome.at("scene").at("models");
  EXPECT_EQ(models.at(0).at("group"), json::value("Table"));
  EXPECT_EQ(models.at(0).at("frozen"), json::value(true));
  EXPECT_FALSE(models.at(1).as_object().contains("frozen"));
  EXPECT_FALSE(after.welcome.at("scene").at("lights").at(0).as_object().contains("group"));
  EXPECT_EQ(after.welcome.at("op_seq").to_number<int>(), 6);
}

}  // namespace
}  // namespace roomcast::server
