// Edit locks over real WebSockets: who holds an object, what others may do
// with it meanwhile, and the ways a lock ends.

#include <gtest/gtest.h>

#include <functional>
#include <memory>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;

// The locks participant `id` holds in a presence message; nothing when `id` is not in it.
std::optional<json::array> locks_of(const json::object& presence, const std::string& id) {
  for (const json::value& p : presence.at("participants").as_array())
    if (text(p.as_object(), "id") == id) return p.at("locks").as_array();
  return std::nullopt;
}

// Reads presence messages until one satisfies `want`; false if none does in time.
bool presence_until(peer& who, const std::function<bool(const json::object&)>& want) {
  while (auto p = who.next("presence"))
    if (want(*p)) return true;
  return false;
}

bool holds(peer& watcher, const std::string& id, const json::array& locks) {
  return presence_until(watcher, [&](const json::object& p) { return locks_of(p, id) == locks; });
}

void send_lock(peer& who, json::array ids, int seq) {
  who.send(json::object{{"type", "lock"}, {"seq", seq}, {"ids", std::move(ids)}});
}

// The error answering the sender's last message, or an empty object.
json::object error_after(peer& who) {
  auto e = who.next("error");
  return e ? *e : json::object{};
}

class Locks : public ::testing::Test {
 protected:
  explicit Locks(std::chrono::milliseconds idle = 60s)
      : srv(site, [idle](server_options& o) { o.lock_idle = idle; }) {}

  tiny_site site;
  test_server srv;
  std::unique_ptr<peer> ann = std::make_unique<peer>(srv.port());
  peer bob{srv.port()};
  std::string ann_id = ann->join(srv.editor_token(), "Ann");
  std::string bob_id = bob.join(srv.editor_token(), "Bob");
};

TEST_F(Locks, OthersEditsOfALockedObjectAreRefusedUntilItIsUnlocked) {
  send_lock(*ann, {"m1"}, 1);
  ASSERT_TRUE(holds(bob, ann_id, {"m1"}));

  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  json::object e = error_after(bob);
  EXPECT_EQ(text(e, "code"), "locked");
  EXPECT_EQ(text(e, "message"), "m1 is being edited by Ann");
  EXPECT_EQ(e.at("re").to_number<int>(), 1);
  // A batch holding it, and a lock on it, are refused the same way.
  bob.edit(R"({"op":"batch","ops":[{"op":"set_ambient","ambient":0.5},{"op":"remove_model","id":"m1"}]})", 2);
  EXPECT_EQ(text(error_after(bob), "message"), "m1 is being edited by Ann");
  send_lock(bob, {"l1", "m1"}, 3);
  e = error_after(bob);
  EXPECT_EQ(text(e, "code"), "locked");
  EXPECT_EQ(text(e, "message"), "m1 is being edited by Ann");
  // Other objects are free; the holder edits hers.
  bob.edit(R"({"op":"update_light","id":"l1","power":3})", 4);
  ASSERT_TRUE(bob.next("applied"));
  ann->edit(R"({"op":"update_model","id":"m1","position":[2,0,0]})", 2);
  ASSERT_TRUE(bob.next("applied"));

  ann->send(json::object{{"type", "unlock"}, {"ids", {"m1"}}});
  ASSERT_TRUE(holds(bob, ann_id, {}));
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 5);
  auto applied = bob.next("applied");
  ASSERT_TRUE(applied);
  EXPECT_EQ(text(*applied, "by"), bob_id);
}

TEST_F(Locks, ALockEndsWhenItsHolderDisconnects) {
  send_lock(*ann, {"m1"}, 1);
  ASSERT_TRUE(holds(bob, ann_id, {"m1"}));
  ann.reset();  // the connection goes: no resume window for locks
  ASSERT_TRUE(presence_until(bob, [&](const json::object& p) { return !locks_of(p, ann_id); }));
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  ASSERT_TRUE(bob.next("applied"));
}

TEST_F(Locks, AnUndoTouchingALockedObjectIsRefusedAndKeptForLater) {
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  ASSERT_TRUE(bob.next("applied"));
  send_lock(*ann, {"m1"}, 1);
  ASSERT_TRUE(holds(bob, ann_id, {"m1"}));
  bob.edit(R"({"op":"undo"})", 2);
  json::object e = error_after(bob);
  EXPECT_EQ(text(e, "code"), "locked");
  EXPECT_EQ(text(e, "message"), "undo refused: m1 is being edited by Ann");

  ann->send(json::object{{"type", "unlock"}});
  ASSERT_TRUE(holds(bob, ann_id, {}));
  bob.edit(R"({"op":"undo"})", 3);
  auto undone = bob.next("applied");
  ASSERT_TRUE(undone);
  EXPECT_EQ(undone->at("op").at("position"), (json::array{0, 0, 0}));
}

TEST_F(Locks, EditsUnderOneLockAreOneUndoStep) {
  send_lock(*ann, {"m1", "l1"}, 1);
  ASSERT_TRUE(holds(bob, ann_id, {"m1", "l1"}));
  ann->edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 2);
  ann->edit(R"({"op":"batch","ops":[{"op":"update_model","id":"m1","position":[2,0,0]},
                                    {"op":"update_light","id":"l1","power":2}]})",
            3);
  ann->edit(R"({"op":"update_model","id":"m1","position":[3,0,0]})", 4);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(bob.next("applied"));
  ann->send(json::object{{"type", "unlock"}});
  ann->edit(R"({"op":"undo"})", 5);
  auto undone = bob.next("applied");
  ASSERT_TRUE(undone);
  // Both objects as the lock found them.
  const json::array& ops = undone->at("op").at("ops").as_array();
  ASSERT_EQ(ops.size(), 2u);
  EXPECT_EQ(ops[0].at("position"), (json::array{0, 0, 0}));
  EXPECT_EQ(ops[1].at("power").to_number<double>(), 6);
  ann->edit(R"({"op":"undo"})", 6);
  EXPECT_EQ(text(error_after(*ann), "message"), "undo: nothing to undo");
}

TEST_F(Locks, BadLockRequestsAreRefusedAndChangeNothing) {
  send_lock(*ann, {"m1", "m9"}, 1);
  json::object e = error_after(*ann);
  EXPECT_EQ(text(e, "code"), "not_found");
  EXPECT_EQ(text(e, "message"), "lock.ids: no object \"m9\"");
  ann->send_raw(R"({"type":"lock","seq":2,"ids":[["m1"]]})");
  EXPECT_EQ(text(error_after(*ann), "code"), "invalid_argument");
  peer viewer(srv.port());
  ASSERT_FALSE(viewer.join(srv.viewer_token(), "Vi").empty());
  send_lock(viewer, {"m1"}, 1);
  EXPECT_EQ(text(error_after(viewer), "code"), "forbidden");
  // Nobody holds m1.
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  ASSERT_TRUE(bob.next("applied"));
}

TEST_F(Locks, RemovingALockedObjectReleasesIt) {
  send_lock(*ann, {"m1"}, 1);
  ASSERT_TRUE(holds(bob, ann_id, {"m1"}));
  ann->edit(R"({"op":"remove_model","id":"m1"})", 2);
  ASSERT_TRUE(bob.next("applied"));
  EXPECT_TRUE(holds(bob, ann_id, {}));
}

// Short, but long enough for presence to show the lock first under a
// sanitizer's slowness.
class IdleLocks : public Locks {
 protected:
  IdleLocks() : Locks(1500ms) {}
};

TEST_F(IdleLocks, ALockNobodyUsesExpires) {
  send_lock(*ann, {"m1"}, 1);
  ASSERT_TRUE(holds(bob, ann_id, {"m1"}));
  ASSERT_TRUE(holds(bob, ann_id, {}));  // no edit, no renewal: it fell idle
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  ASSERT_TRUE(bob.next("applied"));
}

}  // namespace
}  // namespace roomcast::server
