// Fleet mode end to end: real nodes sharing a real redis-server on loopback.
// One session served by two nodes (an owner and a render replica), edits
// from either applied in one order everywhere, a cold node built from the
// snapshot and the log, ownership moving when the owner goes, Redis down
// refusing edits while frames go on, a regenerated link revoked on every
// node, and an edit lock taken on one node holding on all.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <random>
#include <thread>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/fleet/redis_process.hpp"
#include "tests/fleet/slow_link.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;

class fleet_test : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::have_redis_server()) GTEST_SKIP() << "redis-server is not installed";
    redis_ = std::make_unique<test::redis_process>(scratch_.path() / "redis");
  }

  std::unique_ptr<test_server> node(const std::string& id,
                                    const std::function<void(server_options&)>& more = {}) {
    return std::make_unique<test_server>(site_, [&](server_options& o) {
      o.redis = redis_->url();
      o.node_id = id;
      if (more) more(o);
    });
  }

  // Sends edits until one is applied: the session gets an owner a moment
  // after the first node opens it. The applied message.
  static std::optional<json::object> edit_until_applied(peer& p, const std::string& op, int& seq) {
    const auto deadline = std::chrono::steady_clock::now() + test::long_wait;
    while (std::chrono::steady_clock::now() < deadline) {
      p.edit(op, ++seq);
      for (;;) {
        auto m = p.next_text(5s);
        if (!m) break;
        if (text(*m, "type") == "applied" && m->contains("re") && m->at("re").to_number<int>() == seq)
          return m;
        if (text(*m, "type") == "error" && text(*m, "code") == "unavailable") break;
        if (text(*m, "type") == "error") {
          std::printf("refused: %s\n", json::serialize(*m).c_str());
          return std::nullopt;
        }
      }
      std::this_thread::sleep_for(100ms);
    }
    return std::nullopt;
  }

  // The token of a link ("/?session=S#token=T").
  static std::string token_of(const json::value& link) {
    const std::string s(link.as_string());
    return s.substr(s.find("token=") + 6);
  }

  // `p` asks for a new `role` link: the token its `links` answer gives, "" without one.
  static std::string regenerate(peer& p, const std::string& role, int seq) {
    p.send(json::object{{"type", "regenerate_link"}, {"seq", seq}, {"role", role}});
    auto mine = p.next("links");
    EXPECT_TRUE(mine);
    if (!mine) return "";
    EXPECT_EQ(mine->at("re").to_number<int>(), seq);
    return token_of(mine->at(role));
  }

  // `p` was told its link is dead and closed as a single node closes it.
  static void expect_revoked(peer& p) {
    auto told = p.next("error");
    ASSERT_TRUE(told);
    EXPECT_EQ(text(*told, "code"), "unauthorized");
    EXPECT_EQ(p.wait_closed(), 1008);
    EXPECT_EQ(p.close_reason(), "link_regenerated");
  }

  test::temp_dir scratch_;
  tiny_site site_;
  std::unique_ptr<test::redis_process> redis_;
};

TEST_F(fleet_test, two_nodes_serve_one_session_and_see_each_others_edits_in_one_order) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  // Both nodes have the session from Redis, with the same tokens.
  ASSERT_EQ(a_node->editor_token(), b_node->editor_token());
  peer a(a_node->port()), b(b_node->port());
  const std::string a_id = a.join(a_node->editor_token(), "Ann");
  const std::string b_id = b.join(b_node->editor_token(), "Bob");
  ASSERT_FALSE(a_id.empty());
  ASSERT_FALSE(b_id.empty());
  EXPECT_NE(a_id, b_id) << "client ids are unique in the fleet";
  EXPECT_EQ(text(a.welcome, "node"), "rc1");
  EXPECT_EQ(text(b.welcome, "node"), "rc2");

  // Each sees the other in presence, though they are on different nodes.
  const auto sees = [](peer& p, const std::string& id) {
    const auto deadline = std::chrono::steady_clock::now() + test::long_wait;
    while (std::chrono::steady_clock::now() < deadline) {
      auto m = p.next("presence", 2s);
      if (!m) continue;
      for (const auto& e : m->at("participants").as_array())
        if (text(e.as_object(), "id") == id) return true;
    }
    return false;
  };
  EXPECT_TRUE(sees(a, b_id)) << "rc1's presence lists rc2's participant";
  EXPECT_TRUE(sees(b, a_id)) << "rc2's presence lists rc1's participant";

  // Bob's edit goes to the owner (rc1, which made the session) and comes
  // back to both, numbered once.
  int seq = 0;
  auto mine = edit_until_applied(b, R"({"op":"add_light","position":[0,0.5,1.5],"power":40})", seq);
  ASSERT_TRUE(mine);
  EXPECT_EQ(text(*mine, "by"), b_id);
  auto theirs = a.next("applied");
  ASSERT_TRUE(theirs);
  EXPECT_EQ(theirs->at("op_seq"), mine->at("op_seq"));
  EXPECT_EQ(theirs->at("op"), mine->at("op"));

  // Ann's edit, made on the owner, reaches Bob's replica.
  a.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  auto moved = b.next("applied");
  ASSERT_TRUE(moved);
  EXPECT_EQ(text(*moved, "by"), a_id);
  EXPECT_EQ(moved->at("op").at("position"), (json::array{1, 0, 0}));

  // Bob's undo is kept by the owner: it removes his light, everywhere.
  b.edit(R"({"op":"undo"})", ++seq);
  auto undone = b.next("applied");
  ASSERT_TRUE(undone);
  EXPECT_EQ(text(undone->at("op").as_object(), "op"), "remove_light");
  ASSERT_TRUE(a.next("applied"));
  // A refusal by the owner comes back to Bob alone.
  b.edit(R"({"op":"update_model","id":"m99","position":[1,0,0]})", ++seq);
  auto refused = b.next("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ(text(*refused, "code"), "not_found");
  EXPECT_EQ(refused->at("re").to_number<int>(), seq);

  // The replica renders the edited level: a newcomer there sees it.
  peer c(b_node->port());
  ASSERT_FALSE(c.join(b_node->viewer_token(), "Cy").empty());
  EXPECT_EQ(c.welcome.at("op_seq").to_number<int>(), moved->at("op_seq").to_number<int>() + 1)
      << "the undo, and no number for the refusal";
  const auto& models = c.welcome.at("scene").at("models").as_array();
  ASSERT_FALSE(models.empty());
  EXPECT_EQ(models[0].at("position"), (json::array{1, 0, 0}));
  EXPECT_EQ(c.welcome.at("scene").at("lights").as_array().size(),
            a.welcome.at("scene").at("lights").as_array().size());
  EXPECT_GT(c.frames_within(2s), 0);
}

TEST_F(fleet_test, sessions_are_made_once_in_the_fleet_and_listed_by_every_node) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  const std::string body = R"({"level":"default"})";
  auto made =
      test::http_call(a_node->port(), "POST", "/api/sessions?session=other", body, a_node->admin_token());
  ASSERT_EQ(made.status, 201) << made.body;
  auto again =
      test::http_call(b_node->port(), "POST", "/api/sessions?session=other", body, b_node->admin_token());
  EXPECT_EQ(again.status, 409) << again.body;
  EXPECT_NE(again.body.find("exists in the fleet"), std::string::npos) << again.body;

  // rc2 never opened "other", yet lists it, with working links.
  auto listed = test::http_call(b_node->port(), "GET", "/api/sessions", "", b_node->admin_token());
  ASSERT_EQ(listed.status, 200) << listed.body;
  const auto sessions = json::parse(listed.body).at("sessions").as_array();
  std::vector<std::string> names;
  for (const auto& s : sessions) names.push_back(text(s.as_object(), "session"));
  EXPECT_EQ(names, (std::vector<std::string>{"lobby", "other"}));
  const std::string link = text(sessions[1].as_object(), "editor_link");
  const std::string token = link.substr(link.find("token=") + 6);
  peer p(b_node->port());
  EXPECT_FALSE(p.join(token, "Dee", "other").empty()) << "rc2 opens the session from Redis";
}

TEST_F(fleet_test, random_ops_leave_the_same_scene_on_owner_replica_and_a_cold_node) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  peer a(a_node->port()), b(b_node->port());
  a.join(a_node->editor_token(), "Ann");
  b.join(b_node->editor_token(), "Bob");
  int seq_a = 0, seq_b = 0;
  ASSERT_TRUE(edit_until_applied(b, R"({"op":"add_light","position":[0,1,0],"power":10})", seq_b));
  std::mt19937 rng(7);
  const int ops = 1000;
  for (int i = 0; i < ops; ++i) {
    peer& p = (rng() % 2) ? a : b;
    int& seq = (&p == &a) ? seq_a : seq_b;
    const int kind = int(rng() % 6);
    const std::string x = std::to_string(double(rng() % 200) / 100.0 - 1.0);
    std::string op;
    if (kind == 0) op = R"({"op":"undo"})";
    if (kind == 1) op = R"({"op":"redo"})";
    if (kind == 2) op = R"({"op":"update_model","id":"m1","position":[)" + x + ",0,2]}";
    if (kind == 3) op = R"({"op":"update_model","id":"m1","rotation":[0,)" + x + ",0]}";
    // Refused once undo has taken the light away: refusals are part of the mix.
    if (kind == 4) op = R"({"op":"update_light","id":"l1","power":)" + std::to_string(rng() % 50) + "}";
    if (kind == 5)
      op = R"({"op":"set_ambient","ambient":)" + std::to_string(double(rng() % 100) / 100.0) + "}";
    p.edit(op, ++seq);
    // One at a time: the answer (applied, or a refusal such as nothing to undo).
    for (;;) {
      auto m = p.next_text(test::long_wait);
      ASSERT_TRUE(m) << "op " << i << " got no answer";
      if (m->contains("re") && m->at("re").to_number<int>() == seq) break;
    }
  }
  // Settle: a last edit seen by both.
  a.edit(R"({"op":"update_model","id":"m1","scale":[2,2,2]})", ++seq_a);
  const auto last_of = [](peer& p) {
    std::optional<json::object> last;
    while (auto m = p.next("applied", 3s)) last = m;
    return last;
  };
  auto la = last_of(a), lb = last_of(b);
  ASSERT_TRUE(la && lb);
  EXPECT_EQ(la->at("op_seq"), lb->at("op_seq"));

  // Newcomers on each node, and on a node that was not running, are
  // welcomed with the same scene at the same op.
  auto c_node = node("rc3");
  peer wa(a_node->port()), wb(b_node->port()), wc(c_node->port());
  wa.join(a_node->viewer_token(), "A");
  wb.join(b_node->viewer_token(), "B");
  wc.join(c_node->viewer_token(), "C");
  ASSERT_FALSE(wa.welcome.empty() || wb.welcome.empty() || wc.welcome.empty());
  EXPECT_EQ(wa.welcome.at("op_seq"), la->at("op_seq"));
  EXPECT_EQ(wb.welcome.at("op_seq"), la->at("op_seq"));
  EXPECT_EQ(wc.welcome.at("op_seq"), la->at("op_seq"));
  EXPECT_EQ(json::serialize(wa.welcome.at("scene")), json::serialize(wb.welcome.at("scene")));
  EXPECT_EQ(json::serialize(wa.welcome.at("scene")), json::serialize(wc.welcome.at("scene")));
}

TEST_F(fleet_test, a_link_regenerated_on_the_owner_is_revoked_on_the_replica) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  const std::string old_viewer = a_node->viewer_token();
  peer ann(a_node->port()), bob(b_node->port()), vic(b_node->port());
  ASSERT_FALSE(ann.join(a_node->editor_token(), "Ann").empty());
  ASSERT_FALSE(bob.join(b_node->editor_token(), "Bob").empty());
  ASSERT_FALSE(vic.join(old_viewer, "Vic").empty());

  const std::string new_viewer = regenerate(ann, "viewer", 3);
  ASSERT_FALSE(new_viewer.empty());
  EXPECT_NE(new_viewer, old_viewer);

  // rc2 closes its viewer of the old link and gives its editor the new one.
  expect_revoked(vic);
  auto theirs = bob.next("links");
  ASSERT_TRUE(theirs);
  EXPECT_EQ(token_of(theirs->at("viewer")), new_viewer);
  EXPECT_EQ(token_of(theirs->at("editor")), a_node->editor_token());
  EXPECT_EQ(b_node->viewer_token(), new_viewer);

  peer stale(b_node->port()), fresh(b_node->port());
  EXPECT_TRUE(stale.join(old_viewer, "Old").empty()) << "rc2 refuses the old viewer link";
  ASSERT_FALSE(fresh.join(new_viewer, "New").empty());
  EXPECT_EQ(text(fresh.welcome, "role"), "viewer");
  // The editors stay.
  int seq = 10;
  EXPECT_TRUE(edit_until_applied(bob, R"({"op":"set_ambient","ambient":0.5})", seq));
}

TEST_F(fleet_test, a_link_regenerated_on_the_replica_is_revoked_on_the_owner_and_on_a_later_node) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  const std::string old_editor = a_node->editor_token();
  peer ann(a_node->port()), bob(b_node->port()), vic(a_node->port());
  ASSERT_FALSE(ann.join(old_editor, "Ann").empty());
  ASSERT_FALSE(bob.join(old_editor, "Bob").empty());
  ASSERT_FALSE(vic.join(a_node->viewer_token(), "Vic").empty());

  // Bob, on the replica, makes a new editor link: Ann (on the owner) joined
  // with the old one and is closed; Bob, who asked, stays.
  const std::string new_editor = regenerate(bob, "editor", 4);
  ASSERT_FALSE(new_editor.empty());
  EXPECT_NE(new_editor, old_editor);
  expect_revoked(ann);
  EXPECT_EQ(a_node->editor_token(), new_editor);

  peer stale(a_node->port()), fresh(a_node->port());
  EXPECT_TRUE(stale.join(old_editor, "Old").empty()) << "rc1 refuses the old editor link";
  ASSERT_FALSE(fresh.join(new_editor, "New").empty());
  EXPECT_EQ(text(fresh.welcome, "role"), "editor");
  EXPECT_EQ(token_of(fresh.welcome.at("links").at("editor")), new_editor);
  // The viewer link did not change: the viewer stays.
  vic.send(json::object{{"type", "look"}, {"dyaw", 20}, {"dpitch", 0}});
  EXPECT_GT(vic.frames_within(2s), 0);

  // A node that opens the session afterwards has the new link only.
  auto c_node = node("rc3");
  peer late_stale(c_node->port()), late(c_node->port());
  EXPECT_TRUE(late_stale.join(old_editor, "Old").empty());
  EXPECT_FALSE(late.join(new_editor, "Cy").empty());

  // Bob's edits still reach the owner.
  int seq = 10;
  EXPECT_TRUE(edit_until_applied(bob, R"({"op":"set_ambient","ambient":0.5})", seq));
}

// Sends `op` as participant `id` until an answer other than `locked` comes:
// the applied message, or none.
std::optional<json::object> edit_until_unlocked(peer& p, const std::string& id, const std::string& op,
                                                int& seq) {
  const auto deadline = std::chrono::steady_clock::now() + test::long_wait;
  while (std::chrono::steady_clock::now() < deadline) {
    p.edit(op, ++seq);
    for (;;) {
      auto m = p.next_text(5s);
      if (!m) return std::nullopt;
      if (!m->contains("re") || m->at("re").to_number<int>() != seq) continue;
      if (text(*m, "type") == "applied" && text(*m, "by") == id) return m;
      if (text(*m, "type") != "error") continue;
      if (text(*m, "code") != "locked") return std::nullopt;
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  return std::nullopt;
}

// `p` is shown, in presence, that participant `id` holds `object`.
bool shows_lock(peer& p, const std::string& id, const std::string& object) {
  const auto deadline = std::chrono::steady_clock::now() + test::long_wait;
  while (std::chrono::steady_clock::now() < deadline) {
    auto m = p.next("presence", 2s);
    if (!m) continue;
    for (const auto& e : m->at("participants").as_array())
      if (text(e.as_object(), "id") == id && e.at("locks") == json::array{json::value(object)}) return true;
  }
  return false;
}

TEST_F(fleet_test, an_edit_lock_taken_on_one_node_holds_on_every_node) {
  // Locks that never fall idle here: what lets them go is the test's.
  const auto no_idle = [](server_options& o) { o.lock_idle = std::chrono::hours(1); };
  auto a_node = node("rc1", no_idle);
  auto b_node = node("rc2", no_idle);
  peer ann(a_node->port()), bob(b_node->port());
  const std::string ann_id = ann.join(a_node->editor_token(), "Ann");
  const std::string bob_id = bob.join(b_node->editor_token(), "Bob");
  ASSERT_FALSE(ann_id.empty() || bob_id.empty());
  int seq_a = 0, seq_b = 0;
  ASSERT_TRUE(edit_until_applied(bob, R"({"op":"set_ambient","ambient":0.4})", seq_b)) << "rc1 owns it";

  // Bob, on the replica, locks m1: both nodes show it, and the owner
  // refuses Ann's edit and Ann's lock of it, as a single node does.
  bob.send(json::object{{"type", "lock"}, {"seq", ++seq_b}, {"ids", json::array{"m1"}}});
  EXPECT_TRUE(shows_lock(ann, bob_id, "m1")) << "rc1's presence shows Bob's lock";
  EXPECT_TRUE(shows_lock(bob, bob_id, "m1")) << "rc2's presence shows Bob's lock";
  ann.edit(R"({"op":"update_model","id":"m1","position":[2,0,0]})", ++seq_a);
  auto refused = ann.next("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ(text(*refused, "code"), "locked");
  EXPECT_EQ(text(*refused, "message"), "m1 is being edited by Bob");
  ann.send(json::object{{"type", "lock"}, {"seq", ++seq_a}, {"ids", json::array{"m1"}}});
  auto lock_refused = ann.next("error");
  ASSERT_TRUE(lock_refused);
  EXPECT_EQ(text(*lock_refused, "code"), "locked");
  // The holder edits it.
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", ++seq_b);
  auto held = bob.next("applied");
  ASSERT_TRUE(held);
  EXPECT_EQ(text(*held, "by"), bob_id);

  // Unlocked on rc2, Ann's edit is applied.
  bob.send(json::object{{"type", "unlock"}});
  auto applied =
      edit_until_unlocked(ann, ann_id, R"({"op":"update_model","id":"m1","position":[3,0,0]})", seq_a);
  ASSERT_TRUE(applied);
  EXPECT_EQ(text(*applied, "by"), ann_id);

  // Ann's lock, on the owner, holds against Bob's edit from the replica.
  ann.send(json::object{{"type", "lock"}, {"seq", ++seq_a}, {"ids", json::array{"m1"}}});
  EXPECT_TRUE(shows_lock(bob, ann_id, "m1"));
  bob.edit(R"({"op":"update_model","id":"m1","position":[4,0,0]})", ++seq_b);
  auto bob_refused = bob.next("error");
  ASSERT_TRUE(bob_refused);
  EXPECT_EQ(text(*bob_refused, "code"), "locked");
  EXPECT_EQ(text(*bob_refused, "message"), "m1 is being edited by Ann");
  ann.send(json::object{{"type", "unlock"}});

  // A lock of a node that stops goes with it.
  bob.send(json::object{{"type", "lock"}, {"seq", ++seq_b}, {"ids", json::array{"m1"}}});
  ASSERT_TRUE(shows_lock(ann, bob_id, "m1"));
  b_node.reset();
  EXPECT_TRUE(
      edit_until_unlocked(ann, ann_id, R"({"op":"update_model","id":"m1","position":[5,0,0]})", seq_a));
}

// Every node keeps everyone's undo steps from the log, as the owner decided
// them (two quick moves of one object are one step): the node that owns the
// session next undoes the right one.
TEST_F(fleet_test, an_undo_after_ownership_moves_undoes_the_right_step) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  peer bob(b_node->port());
  const std::string bob_id = bob.join(b_node->editor_token(), "Bob");
  ASSERT_FALSE(bob_id.empty());
  int seq = 0;
  ASSERT_TRUE(edit_until_applied(bob, R"({"op":"set_ambient","ambient":0.4})", seq)) << "rc1 owns it";
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", ++seq);
  ASSERT_TRUE(bob.next("applied"));
  bob.edit(R"({"op":"update_model","id":"m1","position":[2,0,0]})", ++seq);
  ASSERT_TRUE(bob.next("applied"));

  a_node.reset();  // the owner goes: rc2 owns the session, and decides Bob's undo
  auto undone = edit_until_applied(bob, R"({"op":"undo"})", seq);
  ASSERT_TRUE(undone) << "rc2 owns the session and undoes";
  EXPECT_EQ(text(*undone, "by"), bob_id);
  const json::object& op = undone->at("op").as_object();
  EXPECT_EQ(text(op, "op"), "update_model");
  EXPECT_EQ(op.at("position"), (json::array{0, 0, 0})) << "both moves were one step: m1 back where it began";
  bob.edit(R"({"op":"undo"})", ++seq);
  auto second = bob.next("applied");
  ASSERT_TRUE(second);
  EXPECT_EQ(text(second->at("op").as_object(), "op"), "set_ambient");
  EXPECT_EQ(second->at("op").at("ambient"), json::value(0.3));
  // And the redo of it, then nothing more to undo than the move.
  bob.edit(R"({"op":"redo"})", ++seq);
  auto redone = bob.next("applied");
  ASSERT_TRUE(redone);
  EXPECT_EQ(redone->at("op").at("ambient"), json::value(0.4));
  bob.edit(R"({"op":"undo"})", ++seq);
  ASSERT_TRUE(bob.next("applied"));
  bob.edit(R"({"op":"undo"})", ++seq);
  auto none = bob.next("error");
  ASSERT_TRUE(none);
  EXPECT_EQ(text(*none, "message"), "undo: nothing to undo");
}

// The owner's locks are in the fleet's shared state: the next owner takes
// them over, so a lock held through the move still refuses everyone else.
TEST_F(fleet_test, a_lock_held_through_an_ownership_move_still_refuses_another_editor) {
  const auto no_idle = [](server_options& o) { o.lock_idle = std::chrono::hours(1); };
  auto a_node = node("rc1", no_idle);
  auto b_node = node("rc2", no_idle);
  auto c_node = node("rc3", no_idle);
  peer bob(b_node->port()), cat(c_node->port());
  const std::string bob_id = bob.join(b_node->editor_token(), "Bob");
  const std::string cat_id = cat.join(c_node->editor_token(), "Cat");
  ASSERT_FALSE(bob_id.empty() || cat_id.empty());
  int seq_b = 0, seq_c = 0;
  ASSERT_TRUE(edit_until_applied(bob, R"({"op":"set_ambient","ambient":0.4})", seq_b)) << "rc1 owns it";
  bob.send(json::object{{"type", "lock"}, {"seq", ++seq_b}, {"ids", json::array{"m1"}}});
  ASSERT_TRUE(shows_lock(cat, bob_id, "m1")) << "rc3 is shown the lock rc1 holds for Bob";

  a_node.reset();  // the owner goes; rc2 or rc3 owns the session next
  // Cat's edit is refused for Bob's lock by the new owner, whichever it is.
  const auto deadline = std::chrono::steady_clock::now() + test::long_wait;
  std::optional<json::object> answer;
  while (std::chrono::steady_clock::now() < deadline) {
    cat.edit(R"({"op":"update_model","id":"m1","position":[3,0,0]})", ++seq_c);
    for (;;) {
      answer = cat.next_text(5s);
      if (!answer || (answer->contains("re") && answer->at("re").to_number<int>() == seq_c)) break;
    }
    if (answer && !(text(*answer, "type") == "error" && text(*answer, "code") == "unavailable")) break;
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(answer) << "the session has a new owner";
  EXPECT_EQ(text(*answer, "type"), "error");
  EXPECT_EQ(text(*answer, "code"), "locked");
  EXPECT_EQ(text(*answer, "message"), "m1 is being edited by Bob");
  // The holder edits it, and once it lets go, Cat may.
  bob.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", ++seq_b);
  auto held = bob.next("applied");
  ASSERT_TRUE(held);
  EXPECT_EQ(text(*held, "by"), bob_id);
  bob.send(json::object{{"type", "unlock"}});
  EXPECT_TRUE(
      edit_until_unlocked(cat, cat_id, R"({"op":"update_model","id":"m1","position":[4,0,0]})", seq_c));
}

// Presence goes over a stream that wakes every node's reader: a camera
// turning on one node moves its avatar on another as often as the node
// draws avatars, far more than the 20 times a second asked.
TEST_F(fleet_test, another_nodes_avatar_moves_at_least_20_times_a_second) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  peer ann(a_node->port()), bob(b_node->port());
  ASSERT_FALSE(ann.join(a_node->editor_token(), "Ann").empty());
  ASSERT_FALSE(bob.join(b_node->editor_token(), "Bob").empty());
  const auto received = [&] {
    const std::string body = test::http_request(b_node->port(), "/metrics").body;
    const std::string key = "roomcast_fleet_presence_messages_total{session=\"lobby\"} ";
    const auto at = body.find(key);
    return at == std::string::npos ? -1.0 : std::stod(body.substr(at + key.size()));
  };
  ASSERT_GE(received(), 0.0) << "rc2's /metrics counts presence messages";
  std::this_thread::sleep_for(500ms);
  const double before = received();
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < 2s) {
    ann.send(json::object{{"type", "look"}, {"dyaw", 2}, {"dpitch", 0}});
    (void)ann.frames_within(15ms);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Less one message a second: a node says it lives once a second, moving or not.
  const double rate = (received() - before) / seconds - 1.0;
  std::printf("another node's avatar: %.1f moves a second\n", rate);
  EXPECT_GE(rate, 20.0);
}

// Every call that waits on Redis runs off the I/O threads. With Redis
// 200 ms a round trip away (100 ms each way, through a slow proxy), a node
// with one I/O thread answers /healthz at once all along while its clients
// edit, open a session it has not got, and list and make sessions.
TEST_F(fleet_test, a_slow_redis_never_stalls_an_io_thread) {
  auto a_node = node("rc1");
  const std::string body = R"({"level":"default"})";
  auto other =
      test::http_call(a_node->port(), "POST", "/api/sessions?session=other", body, a_node->admin_token());
  ASSERT_EQ(other.status, 201) << other.body;
  const std::string other_link = text(json::parse(other.body).as_object(), "editor_link");

  test::slow_link slow(redis_->port(), 100ms);
  auto b_node = std::make_unique<test_server>(site_, [&](server_options& o) {
    o.redis = slow.url();
    o.node_id = "rc2";
    o.io_threads = 1;
  });
  std::atomic<bool> done{false};
  double worst_ms = 0;
  int probes = 0;
  std::thread probe([&] {
    while (!done) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = test::http_request(b_node->port(), "/healthz");
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      EXPECT_EQ(r.status, 200);
      worst_ms = std::max(worst_ms, ms);
      ++probes;
      std::this_thread::sleep_for(10ms);
    }
  });

  peer bob(b_node->port());
  ASSERT_FALSE(bob.join(b_node->editor_token(), "Bob").empty());
  int seq = 0;
  ASSERT_TRUE(edit_until_applied(bob, R"({"op":"set_ambient","ambient":0.4})", seq));
  for (int i = 1; i <= 3; ++i) {
    bob.edit(R"({"op":"update_model","id":"m1","position":[)" + std::to_string(i) + ",0,0]}", ++seq);
    ASSERT_TRUE(bob.next("applied"));
  }
  auto listed = test::http_call(b_node->port(), "GET", "/api/sessions", "", b_node->admin_token());
  EXPECT_EQ(listed.status, 200) << listed.body;
  EXPECT_NE(listed.body.find("\"other\""), std::string::npos) << listed.body;
  auto third =
      test::http_call(b_node->port(), "POST", "/api/sessions?session=third", body, b_node->admin_token());
  EXPECT_EQ(third.status, 201) << third.body;
  peer dee(b_node->port());
  EXPECT_FALSE(dee.join(other_link.substr(other_link.find("token=") + 6), "Dee", "other").empty())
      << "rc2 opens the session from Redis";
  done = true;
  probe.join();
  std::printf("one I/O thread, Redis 200 ms away: %d probes, the slowest answered in %.1f ms\n", probes,
              worst_ms);
  EXPECT_GT(probes, 20);
  // A call to Redis on the I/O thread would hold it 200 ms or more.
  EXPECT_LT(worst_ms, 100.0);
}

TEST_F(fleet_test, the_replica_takes_over_when_the_owner_stops_and_redis_down_refuses_edits) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  peer b(b_node->port());
  const std::string b_id = b.join(b_node->editor_token(), "Bob");
  int seq = 0;
  ASSERT_TRUE(edit_until_applied(b, R"({"op":"update_model","id":"m1","position":[1,0,0]})", seq));
  a_node.reset();  // the owner stops (its lease let go)
  auto after = edit_until_applied(b, R"({"op":"update_model","id":"m1","position":[2,0,0]})", seq);
  ASSERT_TRUE(after) << "rc2 owns the session now";
  EXPECT_EQ(after->at("op_seq").to_number<int>(), 2) << "no op lost, none twice";
  EXPECT_NE(
      test::http_request(b_node->port(), "/metrics").body.find("roomcast_session_owner{session=\"lobby\"} 1"),
      std::string::npos);

  redis_->kill();
  b.edit(R"({"op":"update_model","id":"m1","position":[3,0,0]})", ++seq);
  auto refused = b.next("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ(text(*refused, "code"), "unavailable");
  b.send(json::object{{"type", "look"}, {"dyaw", 20}, {"dpitch", 0}});
  EXPECT_GT(b.frames_within(2s), 0) << "frames go on without Redis";
  // A new link cannot be made for the fleet: nothing changes.
  const std::string viewer = b_node->viewer_token();
  b.send(json::object{{"type", "regenerate_link"}, {"seq", ++seq}, {"role", "viewer"}});
  auto no_link = b.next("error");
  ASSERT_TRUE(no_link);
  EXPECT_EQ(text(*no_link, "code"), "unavailable");
  EXPECT_EQ(no_link->at("re").to_number<int>(), seq);
  EXPECT_EQ(b_node->viewer_token(), viewer);
}

}  // namespace
}  // namespace roomcast::server
