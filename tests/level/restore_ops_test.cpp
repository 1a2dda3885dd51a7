// restore_ops: the batch it makes, applied to the current level, gives the
// target level exactly, whatever lies between them.

#include <gtest/gtest.h>

#include <boost/json.hpp>

#include "level/edit_ops.hpp"
#include "level/restore_ops.hpp"
#include "level/session_history.hpp"

namespace roomcast::level {
namespace {

namespace json = boost::json;

level_doc level_with(std::vector<std::string> model_ids) {
  level_doc l;
  l.name = "room";
  for (const std::string& id : model_ids) {
    model_doc m;
    m.id = id;
    m.asset = "cube.obj";
    l.models.push_back(m);
  }
  light_doc light;
  light.id = "l1";
  l.lights.push_back(light);
  return l;
}

TEST(RestoreOps, NothingWhenTheLevelsAreTheSame) {
  EXPECT_TRUE(restore_ops(level_with({"m1", "m2"}), level_with({"m1", "m2"})).empty());
}

TEST(RestoreOps, RemovesUpdatesAddsAndLevelFieldsInThatOrder) {
  level_doc now = level_with({"m1", "m2", "m4"});
  level_doc then = level_with({"m3", "m1", "m2"});
  then.models[1].name = "kept";
  then.models[1].position = {1, 2, 3};
  now.models[0].texture = "wood.png";
  then.fov = 80;
  then.sun = sun_doc{};
  const json::array ops = restore_ops(now, then);
  ASSERT_EQ(ops.size(), 5u);
  EXPECT_EQ(ops[0].at("op"), json::value("remove_model"));
  EXPECT_EQ(ops[0].at("id"), json::value("m4"));
  EXPECT_EQ(ops[1].at("op"), json::value("update_model"));
  EXPECT_EQ(ops[1].at("name"), json::value("kept"));
  EXPECT_EQ(ops[1].at("texture"), json::value(nullptr));  // the override now holds is taken off
  EXPECT_EQ(ops[2].at("op"), json::value("add_model"));
  EXPECT_EQ(ops[2].at("id"), json::value("m3"));
  EXPECT_EQ(ops[2].at("index"), json::value(0));
  EXPECT_EQ(ops[3].at("op"), json::value("set_sun"));
  EXPECT_EQ(ops[4].at("op"), json::value("set_level"));
}

TEST(RestoreOps, AnObjectOutOfOrderIsRemovedAndAddedBack) {
  const json::array ops = restore_ops(level_with({"m2", "m1"}), level_with({"m1", "m2"}));
  ASSERT_EQ(ops.size(), 2u);
  EXPECT_EQ(ops[0].at("op"), json::value("remove_model"));
  EXPECT_EQ(ops[1].at("op"), json::value("add_model"));
  EXPECT_EQ(ops[1].at("index"), json::value(ops[0].at("id") == json::value("m1") ? 0 : 1));
}

TEST(SessionHistory, PagesAreNewestFirstAndTheBaseMovesAtTheWindow) {
  session_history h(5, 3);
  level_doc l = level_with({"m1"});
  h.rebase(0, l);
  for (std::uint64_t i = 1; i <= 7; ++i)
    h.record({i, "c1", "Ann", std::int64_t(i), "op", json::object{{"op", "set_ambient"}, {"ambient", 0.1}}},
             l);
  // 5 listed at most (3..7); the base moved at op 3 and at op 6.
  EXPECT_EQ(h.base(), 6u);
  history_page p = h.page(std::nullopt, 2);
  ASSERT_EQ(p.entries.size(), 2u);
  EXPECT_EQ(p.entries[0]->op_seq, 7u);
  EXPECT_TRUE(p.more);
  p = h.page(4, 10);
  ASSERT_EQ(p.entries.size(), 1u);
  EXPECT_EQ(p.entries[0]->op_seq, 3u);
  EXPECT_FALSE(p.more);
  EXPECT_TRUE(p.entries[0]->op.empty());  // before the base: its op is let go
}

TEST(SessionHistory, DescribesABatchInOneBoundedLine) {
  json::array members;
  for (int i = 0; i < 200; ++i)
    members.push_back(json::object{{"op", "remove_model"}, {"id", "m" + std::to_string(i)}});
  const std::string what = describe_op(json::object{{"op", "batch"}, {"ops", members}});
  EXPECT_EQ(what.substr(0, 39), "batch of 200: remove_model m0, remove_m");
  EXPECT_LE(what.size(), 200u);
  EXPECT_EQ(what.substr(what.size() - 3), "...");
}

}  // namespace
}  // namespace roomcast::level
