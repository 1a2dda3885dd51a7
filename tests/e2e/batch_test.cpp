// The batch op over real WebSockets: many objects changed as one op, one
// "applied", one journal record and one undo step, all or nothing.

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using test::peer;
using test::temp_dir;
using test::test_server;
using test::text;
using test::tiny_site;

std::size_t journal_records(const fs::path& state) {
  std::ifstream in(state / "lobby" / "journal", std::ios::binary);
  return std::size_t(std::count(std::istreambuf_iterator<char>(in), {}, '\n'));
}

// A batch of `n` members made by `member(i)`.
template <class F>
json::object batch(int n, F member) {
  json::array ops;
  for (int i = 0; i < n; ++i) ops.push_back(member(i));
  return json::object{{"type", "edit"}, {"op", "batch"}, {"ops", std::move(ops)}};
}

// The scene a newcomer is welcomed with.
json::value scene_now(const test_server& srv) {
  peer look(srv.port());
  EXPECT_FALSE(look.join(srv.viewer_token(), "Look").empty());
  return look.welcome.at("scene");
}

class Batch : public ::testing::Test {
 protected:
  // Ann adds 50 models in one batch; their ids.
  std::vector<std::string> add_fifty() {
    json::object adds = batch(50, [](int i) {
      return json::object{{"op", "add_model"}, {"asset", "cube.obj"}, {"position", {0.1 * i, 0, -0.3 * i}}};
    });
    adds["seq"] = 1;
    ann.send(adds);
    auto added = ann.next("applied");
    EXPECT_TRUE(added);
    std::vector<std::string> ids;
    if (!added) return ids;
    for (const json::value& m : added->at("op").at("ops").as_array())
      ids.push_back(text(m.as_object(), "id"));
    return ids;
  }

  tiny_site site;
  test_server srv{site};
  peer ann{srv.port()}, bob{srv.port()};
  std::string ann_id = ann.join(srv.editor_token(), "Ann");
  std::string bob_id = bob.join(srv.editor_token(), "Bob");
};

TEST_F(Batch, FiftyModelsMovedInOneBatchAreOneAppliedOneRecordAndOneUndo) {
  const std::vector<std::string> ids = add_fifty();
  ASSERT_EQ(ids.size(), 50u);
  ASSERT_TRUE(bob.next("applied"));
  const json::value before = scene_now(srv);
  const std::size_t records = journal_records(srv.state_dir());

  json::object move = batch(50, [&](int i) {
    return json::object{
        {"op", "update_model"}, {"id", ids[std::size_t(i)]}, {"position", {1.5 + i, 0.25, 3}}};
  });
  move["seq"] = 2;
  ann.send(move);
  auto moved = bob.next("applied");
  ASSERT_TRUE(moved);
  EXPECT_EQ(moved->at("op_seq").to_number<int>(), 2);
  EXPECT_EQ(text(*moved, "by"), ann_id);
  const json::array& members = moved->at("op").at("ops").as_array();
  ASSERT_EQ(members.size(), 50u);
  EXPECT_EQ(members[49].at("position"), (json::array{50.5, 0.25, 3}));
  EXPECT_EQ(journal_records(srv.state_dir()), records + 1);
  EXPECT_NE(scene_now(srv), before);

  ann.edit(R"({"op":"undo"})", 3);
  auto undone = bob.next("applied");
  ASSERT_TRUE(undone);
  // The op right after the batch's: the batch took one number, one message.
  EXPECT_EQ(undone->at("op_seq").to_number<int>(), 3);
  EXPECT_EQ(undone->at("op").at("ops").as_array().size(), 50u);
  EXPECT_EQ(scene_now(srv), before);  // every model back, bit for bit
  EXPECT_EQ(journal_records(srv.state_dir()), records + 2);

  ann.edit(R"({"op":"redo"})", 4);
  ASSERT_TRUE(bob.next("applied"));
  const json::array models = scene_now(srv).at("models").as_array();
  ASSERT_EQ(models.size(), 51u);
  EXPECT_EQ(models[11].at("id"), json::value(ids[10]));
  EXPECT_EQ(models[11].at("position"), (json::array{11.5, 0.25, 3}));
}

TEST_F(Batch, OneInvalidMemberChangesNothingAndIsNamed) {
  const std::vector<std::string> ids = add_fifty();
  ASSERT_EQ(ids.size(), 50u);
  ASSERT_TRUE(bob.next("applied"));
  const json::value before = scene_now(srv);
  json::object move = batch(50, [&](int i) {
    json::object m{{"op", "update_model"}, {"id", ids[std::size_t(i)]}, {"position", {1.0 * i, 0, 0}}};
    if (i == 37) m["position"] = json::array{1, 2};
    return m;
  });
  move["seq"] = 2;
  ann.send(move);
  auto e = ann.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");
  const std::string message = text(*e, "message");
  EXPECT_TRUE(message.starts_with("ops[37] (update_model " + ids[37] + "): position: ")) << message;
  EXPECT_EQ(scene_now(srv), before);
  // No number was used: the next op is 2.
  ann.edit(R"({"op":"set_ambient","ambient":0.5})", 3);
  auto next = bob.next("applied");
  ASSERT_TRUE(next);
  EXPECT_EQ(next->at("op_seq").to_number<int>(), 2);
}

TEST_F(Batch, MalformedBatchesAreRefusedWithTheirReason) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"op":"batch","ops":[]})", "ops: an empty batch changes nothing"},
      {R"({"op":"batch","ops":[{"op":"undo"}]})", "ops[0] (undo): op: \"undo\" cannot be in a batch"},
      {R"({"op":"batch","ops":[{"op":"update_model","id":"m1","position":[1e999,0,0]}]})", nullptr},
      {R"({"op":"batch","ops":[{"op":"update_model","id":["m1"]}]})",
       "ops[0] (update_model): id: expected a non-empty string"},
  };
  int seq = 1;
  for (const auto& [op, message] : cases) {
    SCOPED_TRACE(op);
    ann.send_raw(std::string(R"({"type":"edit","seq":)") + std::to_string(seq++) + "," + (op + 1));
    auto e = ann.next("error");
    ASSERT_TRUE(e);
    EXPECT_EQ(text(*e, "code"), "invalid_argument");
    if (message) {
      EXPECT_EQ(text(*e, "message"), message);
    }
  }
  EXPECT_FALSE(bob.skipped_a("applied"));
}

// What a crash leaves (the journal, no snapshot of the batch) replays the
// batch as it was applied, its ids included.
TEST(BatchRecovery, AJournalledBatchIsReplayedWithItsIds) {
  tiny_site site;
  temp_dir copy;
  json::value scene;
  {
    test_server a(site);
    peer p(a.port());
    ASSERT_FALSE(p.join(a.editor_token(), "Ann").empty());
    p.edit(R"({"op":"batch","ops":[{"op":"add_model","asset":"cube.obj","position":[1,0,0]},
                                   {"op":"update_model","id":"m1","scale":0.5},
                                   {"op":"remove_light","id":"l1"},
                                   {"op":"add_light","position":[0,2,0],"power":3}]})",
           1);
    auto applied = p.next("applied");
    ASSERT_TRUE(applied);
    EXPECT_EQ(text(applied->at("op").at("ops").at(0).as_object(), "id"), "m2");
    scene = scene_now(a);
    fs::copy(a.state_dir(), copy.path(), fs::copy_options::recursive);
  }
  ASSERT_EQ(journal_records(copy.path()), 1u);
  test_server b(site, [&](server_options& o) { o.state_dir = copy.path(); });
  peer q(b.port());
  ASSERT_FALSE(q.join(b.editor_token(), "Ann").empty());
  EXPECT_EQ(q.welcome.at("scene"), scene);
  EXPECT_EQ(q.welcome.at("op_seq").to_number<int>(), 1);
  q.edit(R"({"op":"add_light","position":[0,1,0]})", 1);
  auto next = q.next("applied");
  ASSERT_TRUE(next);
  EXPECT_EQ(text(next->at("op").as_object(), "id"), "l3");  // l1 and l2 are never handed out again
}

}  // namespace
}  // namespace roomcast::server
