// The level's own fields (set_level) and the names of objects over real
// WebSockets: applied to everyone, undone in one step, refused field by
// field, written to the level file, and replayed from the journal after
// kill -9.

#include <gtest/gtest.h>

#include <optional>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/scene_model.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/e2e/two_editors.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using test::peer;
using test::scene_now;
using test::text;

constexpr const char* settings_op =
    R"({"op":"set_level","name":"hall","fov":75,"background":"#102030","shadows":true,
        "spawn":{"position":[1,1.7,2],"yaw":90,"pitch":-10}})";

class LevelSettings : public test::two_editors {};

TEST_F(LevelSettings, SetLevelChangesTheLevelForEveryoneAndOneUndoTakesItBack) {
  const json::value before = scene_now(srv.port(), srv.viewer_token());
  EXPECT_EQ(text(ann.welcome, "level"), "tiny");
  ann.edit(settings_op, 1);
  auto applied = bob.next("applied");
  ASSERT_TRUE(applied);
  const json::object& op = applied->at("op").as_object();
  // Every one of the six, the untouched ambient as it was.
  EXPECT_EQ(text(op, "name"), "hall");
  EXPECT_EQ(op.at("fov"), json::value(75));
  EXPECT_EQ(op.at("ambient").as_double(), 0.3);
  EXPECT_EQ(op.at("shadows"), json::value(true));
  EXPECT_EQ(op.at("spawn").at("yaw"), json::value(90));

  std::string level;
  json::object want = before.as_object();
  test::apply(want, op);
  const json::value after = scene_now(srv.port(), srv.viewer_token(), &level);
  EXPECT_EQ(after, json::value(want));
  EXPECT_EQ(after.at("shadows"), json::value(true));
  EXPECT_EQ(after.at("background"), json::value("#102030"));
  EXPECT_EQ(level, "hall");

  ann.edit(R"({"op":"undo"})", 2);
  auto undone = bob.next("applied");
  ASSERT_TRUE(undone);
  EXPECT_EQ(text(undone->at("op").as_object(), "name"), "tiny");
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token(), &level), before);
  EXPECT_EQ(level, "tiny");
}

TEST_F(LevelSettings, EachBadFieldIsRefusedByNameAndChangesNothing) {
  const json::value before = scene_now(srv.port(), srv.viewer_token());
  EXPECT_EQ(refusal(R"({"op":"set_level","fov":10})", 1), "fov: must be in 20..120");
  EXPECT_EQ(refusal(R"({"op":"set_level","shadows":"yes"})", 2), "shadows: expected true or false");
  EXPECT_EQ(refusal(R"({"op":"set_level","spawn":{"pitch":95}})", 3), "spawn.pitch: must be in -89..89");
  EXPECT_EQ(refusal(R"({"op":"set_level","background":"red"})", 4).substr(0, 11), "background:");
  EXPECT_EQ(refusal(R"({"op":"set_level","ambient":2})", 5).substr(0, 8), "ambient:");
  EXPECT_EQ(refusal(R"({"op":"set_level"})", 6),
            "set_level: expected at least one of name, ambient, spawn, fov, background, shadows");
  EXPECT_EQ(refusal(R"({"op":"add_model","asset":"cube.obj","name":")" + std::string(65, 'x') + "\"}", 7),
            "name: at most 64 bytes");
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), before);
}

TEST_F(LevelSettings, NamesAreGivenChangedAndSavedToTheFile) {
  EXPECT_EQ(refusal(R"({"op":"add_model","asset":"cube.obj","name":"left crate"})", 1), "");
  EXPECT_EQ(refusal(R"({"op":"update_light","id":"l1","name":"lamp"})", 2), "");
  EXPECT_EQ(refusal(R"({"op":"update_model","id":"m1","name":"table"})", 3), "");
  // A batch names several at once; and an empty name takes it off.
  EXPECT_EQ(refusal(R"({"op":"batch","ops":[{"op":"update_model","id":"m1","name":""},
                    {"op":"update_light","id":"l1","name":"sun lamp"}]})",
                    4),
            "");
  EXPECT_EQ(refusal(R"({"op":"set_level","shadows":true})", 5), "");
  const json::value scene = scene_now(srv.port(), srv.viewer_token());
  EXPECT_FALSE(scene.at("models").at(0).as_object().contains("name"));
  EXPECT_EQ(scene.at("models").at(1).at("name"), json::value("left crate"));
  EXPECT_EQ(scene.at("lights").at(0).at("name"), json::value("sun lamp"));

  EXPECT_EQ(refusal(R"({"op":"save_level","level":"named"})", 6), "");
  const std::string file = test::read_file(site.levels() / "named.json");
  EXPECT_NE(file.find(R"("name": "left crate")"), std::string::npos) << file;
  EXPECT_NE(file.find(R"("shadows": true)"), std::string::npos) << file;
  // What the file holds loads back as it was.
  EXPECT_EQ(refusal(R"({"op":"load_level","level":"named"})", 7), "");
  EXPECT_EQ(scene_now(srv.port(), srv.viewer_token()), scene);
}

TEST_F(LevelSettings, SaveAsAnotherLevelsNameIsRefusedUnlessItSaysOverwrite) {
  const fs::path theirs = site.levels() / "default.json";
  const std::string before = test::read_file(theirs);
  EXPECT_EQ(refusal(R"({"op":"save_level","level":"mine"})", 1), "");
  EXPECT_EQ(refusal(R"({"op":"update_model","id":"m1","position":[2,0,0]})", 2), "");
  ann.edit(R"({"op":"save_level","level":"default"})", 3);
  auto refused = ann.next("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ(text(*refused, "code"), "exists");
  EXPECT_EQ(text(*refused, "message"),
            R"(level: "default" exists; save with "overwrite": true to replace it)");
  EXPECT_EQ(test::read_file(theirs), before);
  // Its own file is saved over without asking; another's when the request says so.
  EXPECT_EQ(refusal(R"({"op":"save_level","level":"mine"})", 4), "");
  EXPECT_EQ(refusal(R"({"op":"save_level","level":"default","overwrite":true})", 5), "");
  EXPECT_NE(test::read_file(theirs), before);
}

TEST_F(LevelSettings, EveryoneIsToldWhetherTheLevelHasUnsavedChanges) {
  EXPECT_EQ(ann.welcome.at("unsaved"), json::value(false));
  const auto unsaved_after = [&](const std::string& op, int seq) {
    ann.edit(op, seq);
    auto m = bob.next("applied");
    return m ? m->at("unsaved").as_bool() : false;
  };
  EXPECT_TRUE(unsaved_after(R"({"op":"set_level","fov":80})", 1));
  peer carl(srv.port());
  ASSERT_FALSE(carl.join(srv.viewer_token(), "Carl").empty());
  EXPECT_EQ(carl.welcome.at("unsaved"), json::value(true));
  // Undone back to what the file holds, it is saved again.
  EXPECT_FALSE(unsaved_after(R"({"op":"undo"})", 2));
  EXPECT_TRUE(unsaved_after(R"({"op":"set_level","fov":81})", 3));
  EXPECT_FALSE(unsaved_after(R"({"op":"save_level"})", 4));
}

// Applied ops of every new kind survive a kill -9: the journal replays them.
TEST(LevelSettingsRecovery, SetLevelAndNamesReplayAfterKillNine) {
  test::killable_server k;
  peer ann(k.srv->port());
  ASSERT_FALSE(ann.join(k.srv->editor_token(), "Ann").empty());
  json::object scene = ann.welcome.at("scene").as_object();
  int seq = 0;
  test::apply_all(ann, scene,
                  {settings_op, R"({"op":"add_model","asset":"cube.obj","name":"crate"})",
                   R"({"op":"update_light","id":"l1","name":"lamp"})"},
                  seq);
  const std::string token = k.kill_and_restart();
  peer after(k.srv->port());
  ASSERT_FALSE(after.join(token, "After").empty()) << k.srv->log();
  EXPECT_EQ(after.welcome.at("scene"), json::value(scene));
  EXPECT_EQ(text(after.welcome, "level"), "hall");
  EXPECT_EQ(after.welcome.at("op_seq").to_number<int>(), 3);
  // The level file still holds the level before them.
  EXPECT_EQ(after.welcome.at("unsaved"), json::value(true));
}

}  // namespace
}  // namespace roomcast::server
