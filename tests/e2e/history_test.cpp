// The session's history over real WebSockets (docs/protocol.md "History"):
// pages newest first with who, when and what; restore as one batch that one
// undo takes away; a restore to before the journal's snapshot refused; a
// restore replayed from the journal after kill -9.

#include <gtest/gtest.h>

#include <chrono>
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
using test::test_server;
using test::text;
using test::tiny_site;

// The page of history that `who` asks for.
json::object history(peer& who, int seq, std::optional<std::uint64_t> before, int limit) {
  json::object ask{{"type", "history"}, {"seq", seq}, {"limit", limit}};
  if (before) ask["before"] = *before;
  who.send(ask);
  auto page = who.next("history");
  return page ? *page : json::object{};
}

std::vector<std::uint64_t> seqs_of(const json::object& page) {
  std::vector<std::uint64_t> out;
  for (const json::value& e : page.at("entries").as_array())
    out.push_back(e.at("op_seq").to_number<std::uint64_t>());
  return out;
}

// Ann's edit `op`: the applied op, or the error's code and message as {"error": ...}.
json::object answer(peer& who, const std::string& op, int seq) {
  who.edit(op, seq);
  for (;;) {
    auto m = who.next_text();
    if (!m) return {{"error", "no answer"}};
    if (!m->contains("re") || m->at("re").to_number<int>() != seq) continue;
    if (text(*m, "type") == "error") return {{"error", text(*m, "code") + ": " + text(*m, "message")}};
    if (text(*m, "type") == "applied") return *m;
  }
}

std::string moved(int x) {
  return R"({"op":"update_model","id":"m1","position":[)" + std::to_string(x) + ",0,0]}";
}

class History : public test::two_editors {};

TEST_F(History, PagesAreNewestFirstWithWhoWhenAndWhat) {
  const auto start = std::chrono::duration_cast<std::chrono::milliseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
  int seq = 0;
  // Five ops by Ann and Bob in turn: op 1..5.
  ASSERT_TRUE(answer(ann, R"({"op":"add_model","asset":"cube.obj","name":"crate"})", ++seq).contains("op"));
  ASSERT_TRUE(answer(bob, moved(1), ++seq).contains("op"));
  ASSERT_TRUE(answer(ann, moved(2), ++seq).contains("op"));
  ASSERT_TRUE(answer(bob, R"({"op":"set_level","fov":70})", ++seq).contains("op"));
  ASSERT_TRUE(answer(ann, R"({"op":"undo"})", ++seq).contains("op"));

  json::object first = history(ann, 100, std::nullopt, 2);
  EXPECT_EQ(seqs_of(first), (std::vector<std::uint64_t>{5, 4}));
  EXPECT_EQ(first.at("more"), json::value(true));
  EXPECT_EQ(first.at("op_seq").to_number<int>(), 5);
  EXPECT_EQ(first.at("restorable_from").to_number<int>(), 0);
  EXPECT_EQ(first.at("re").to_number<int>(), 100);
  const json::object& newest = first.at("entries").as_array()[0].as_object();
  EXPECT_EQ(text(newest, "by"), ann_id);
  EXPECT_EQ(text(newest, "name"), "Ann");
  EXPECT_EQ(text(newest, "what"), "update_model m1");  // the undo of Ann's move, as applied
  EXPECT_GE(newest.at("at").to_number<std::int64_t>(), start);
  EXPECT_EQ(newest.at("restorable"), json::value(true));
  const json::object& second = first.at("entries").as_array()[1].as_object();
  EXPECT_EQ(text(second, "name"), "Bob");
  EXPECT_EQ(text(second, "what"), "set_level \"tiny\"");

  // The next page starts below the last entry of this one; the last page says no more.
  json::object next = history(bob, 101, 4, 2);
  EXPECT_EQ(seqs_of(next), (std::vector<std::uint64_t>{3, 2}));
  EXPECT_EQ(next.at("more"), json::value(true));
  json::object last = history(bob, 102, 2, 2);
  EXPECT_EQ(seqs_of(last), (std::vector<std::uint64_t>{1}));
  EXPECT_EQ(last.at("more"), json::value(false));
  EXPECT_EQ(text(last.at("entries").as_array()[0].as_object(), "what"), "add_model m2 \"crate\"");

  // A viewer may read it; bad paging fields are refused by name.
  peer viewer(srv.port());
  ASSERT_FALSE(viewer.join(srv.viewer_token(), "Val").empty());
  EXPECT_EQ(seqs_of(history(viewer, 1, std::nullopt, 100)).size(), 5u);
  viewer.send_raw(R"({"type":"history","seq":2,"limit":101})");
  auto refused = viewer.next("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ(text(*refused, "code"), "invalid_argument");
  EXPECT_NE(text(*refused, "message").find("history.limit"), std::string::npos) << text(*refused, "message");
}

TEST_F(History, RestoreIsOneBatchThatOneUndoTakesAway) {
  int seq = 0;
  const json::value at0 = scene_now(srv.port(), srv.viewer_token());
  ASSERT_TRUE(answer(ann, moved(1), ++seq).contains("op"));  // op 1
  const json::value at1 = scene_now(srv.port(), srv.viewer_token());
  ASSERT_TRUE(answer(bob, R"({"op":"add_model","asset":"cube.obj","name":"crate"})", ++seq).contains("op"));
  ASSERT_TRUE(answer(bob, R"({"op":"remove_light","id":"l1"})", ++seq).contains("op"));
  ASSERT_TRUE(answer(ann, R"({"op":"set_level","fov":80,"name":"hall"})", ++seq).contains("op"));
  ASSERT_TRUE(answer(ann, moved(5), ++seq).contains("op"));  // op 5
  const json::value at5 = scene_now(srv.port(), srv.viewer_token());

  json::object restored = answer(ann, R"({"op":"restore","to":1})", ++seq);
  ASSERT_TRUE(restored.contains("op")) << restored.at("error");
  EXPECT_EQ(restored.at("op_seq").to_number<int>(), 6);
  const json::object& op = restored.at("op").as_object();
  EXPECT_EQ(text(op, "op"), "batch");
  EXPECT_EQ(op.at("restore_to").to_number<int>(), 1);
  // Bob hears of it as one applied op, like any edit (after Ann's ops 4 and 5).
  std::optional<json::object> bob_saw;
  do bob_saw = bob.next("applied");
  while (bob_saw && bob_saw->at("op_seq").to_number<int>() < 6);
  ASSERT_TRUE(bob_saw);
  EXPECT_EQ(bob_saw->at("op_seq").to_number<int>(), 6);
  EXPECT_EQ(bob_saw->at("op"), restored.at("op"));
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), at1);
  EXPECT_EQ(text(history(bob, 50, std::nullopt, 1).at("entries").as_array()[0].as_object(), "what"),
            "restore to op 1 (4 changes)");

  // One undo takes all of it away; the history keeps both.
  ASSERT_TRUE(answer(ann, R"({"op":"undo"})", ++seq).contains("op"));
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), at5);
  EXPECT_EQ(history(ann, 51, std::nullopt, 100).at("entries").as_array().size(), 7u);

  // Restore to op 0, the level as the session opened it; to where it is already, refused.
  ASSERT_TRUE(answer(bob, R"({"op":"restore","to":0})", ++seq).contains("op"));
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), at0);
  EXPECT_EQ(answer(bob, R"({"op":"restore","to":0})", ++seq).at("error"),
            json::value("invalid_argument: restore to op 0: the level is already as it was then"));
  EXPECT_EQ(answer(bob, R"({"op":"restore","to":99})", ++seq).at("error"),
            json::value("not_found: restore refused: no op 99 in the history"));
  EXPECT_EQ(answer(bob, R"({"op":"restore","to":"one"})", ++seq).at("error"),
            json::value("invalid_argument: restore.to: must be an op number of the history"));

  // Viewers cannot restore.
  peer viewer(srv.port());
  ASSERT_FALSE(viewer.join(srv.viewer_token(), "Val").empty());
  EXPECT_EQ(text(answer(viewer, R"({"op":"restore","to":1})", 1), "error").substr(0, 10), "forbidden:");
}

// With a snapshot every 3 records the journal (and the history's base)
// moves past op 3: entries before it are listed, not restorable, and a
// restore to one is refused as compacted.
TEST(HistoryCompacted, RestoreBeforeTheSnapshotIsRefused) {
  tiny_site site;
  test_server srv{site, [](server_options& o) { o.snapshot_every = 3; }};
  peer ann(srv.port());
  ASSERT_FALSE(ann.join(srv.editor_token(), "Ann").empty());
  for (int i = 1; i <= 4; ++i) ASSERT_TRUE(answer(ann, moved(i), i).contains("op"));
  json::object page = history(ann, 10, std::nullopt, 10);
  EXPECT_EQ(page.at("restorable_from").to_number<int>(), 3);
  const json::array& entries = page.at("entries").as_array();
  ASSERT_EQ(entries.size(), 4u);
  EXPECT_EQ(entries[0].at("restorable"), json::value(true));   // op 4
  EXPECT_EQ(entries[1].at("restorable"), json::value(true));   // op 3: the snapshot's own state
  EXPECT_EQ(entries[2].at("restorable"), json::value(false));  // op 2
  const std::string refused = text(answer(ann, R"({"op":"restore","to":2})", 5), "error");
  EXPECT_EQ(refused.substr(0, 10), "compacted:") << refused;
  EXPECT_NE(refused.find("before op 3"), std::string::npos) << refused;
  ASSERT_TRUE(answer(ann, R"({"op":"restore","to":3})", 6).contains("op"));
}

// A restore is journalled as the batch it applied: after kill -9 the
// recovered level is the restored one, and the history read back from the
// journal still names who made each op.
TEST(HistoryRecovery, RestoreReplaysAfterKillNine) {
  test::killable_server k;
  auto& srv = k.srv;
  peer ann(srv->port());
  ASSERT_FALSE(ann.join(srv->editor_token(), "Ann").empty());
  ASSERT_TRUE(answer(ann, moved(2), 1).contains("op"));
  const json::value at1 = scene_now(srv->port(), srv->editor_token());
  ASSERT_TRUE(answer(ann, R"({"op":"add_model","asset":"cube.obj","name":"crate"})", 2).contains("op"));
  ASSERT_TRUE(answer(ann, R"({"op":"set_level","fov":90})", 3).contains("op"));
  ASSERT_TRUE(answer(ann, R"({"op":"restore","to":1})", 4).contains("op"));
  ASSERT_EQ(scene_now(srv->port(), srv->editor_token()), at1);
  const std::string token = k.kill_and_restart();
  peer after(srv->port());
  ASSERT_FALSE(after.join(token, "After").empty()) << srv->log();
  EXPECT_EQ(after.welcome.at("scene"), at1);
  EXPECT_EQ(after.welcome.at("op_seq").to_number<int>(), 4);
  json::object page = history(after, 1, std::nullopt, 10);
  EXPECT_EQ(seqs_of(page), (std::vector<std::uint64_t>{4, 3, 2, 1}));
  EXPECT_EQ(text(page.at("entries").as_array()[0].as_object(), "name"), "Ann");
  EXPECT_EQ(text(page.at("entries").as_array()[0].as_object(), "what"), "restore to op 1 (2 changes)");
  // The journal's ops are still there to restore to.
  ASSERT_TRUE(answer(after, R"({"op":"restore","to":3})", 1).contains("op"));
  EXPECT_EQ(scene_now(srv->port(), token).at("fov"), json::value(90));
}

}  // namespace
}  // namespace roomcast::server
