// Edits over real WebSockets on loopback: applied broadcasts, refusals, the
// scene every client renders, undo and redo.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <boost/json.hpp>

#include "codecs/image_encoders.hpp"
#include "level/level.hpp"
#include "level/level_files.hpp"
#include "level/level_reader.hpp"
#include "renderer/image.hpp"
#include "renderer/image_io.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::long_wait;
using test::test_server;
using test::tiny_site;
using test::ws_client;

using test::peer;
using test::text;

TEST(Edit, AddLightIsAppliedBroadcastAndBrightensTheOtherClientsFrame) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  const std::string a_id = a.join(srv.editor_token(), "Ann");
  ASSERT_FALSE(b.join(srv.editor_token(), "Bob").empty());
  const double before = b.settled_brightness();
  ASSERT_GE(before, 0);

  a.edit(R"({"op":"add_light","position":[0,0.5,1.5],"power":40})", 5);
  auto mine = a.next("applied");
  ASSERT_TRUE(mine);
  EXPECT_EQ(mine->at("op_seq").to_number<int>(), 1);
  EXPECT_EQ(mine->at("re").to_number<int>(), 5);
  EXPECT_EQ(text(*mine, "by"), a_id);
  const json::object& op = mine->at("op").as_object();
  EXPECT_EQ(text(op, "op"), "add_light");
  EXPECT_EQ(text(op, "id"), "l2");
  EXPECT_EQ(op.at("power").to_number<double>(), 40);
  EXPECT_EQ(text(op, "color"), "#ffffff");

  auto theirs = b.next("applied");
  ASSERT_TRUE(theirs);
  EXPECT_EQ(theirs->at("op_seq").to_number<int>(), 1);
  EXPECT_EQ(text(*theirs, "by"), a_id);
  EXPECT_EQ(theirs->at("op"), mine->at("op"));
  const double after = b.settled_brightness();
  EXPECT_GT(after, before + 5) << "before " << before << ", after " << after;

  // A newcomer is welcomed with the edited level and the current number.
  peer c(srv.port());
  ASSERT_FALSE(c.join(srv.viewer_token(), "Cy").empty());
  EXPECT_EQ(c.welcome.at("op_seq").to_number<int>(), 1);
  EXPECT_EQ(c.welcome.at("scene").at("lights").as_array().size(), 2u);
}

TEST(Edit, RejectedEditIsAnsweredToTheSenderOnlyAndTakesNoNumber) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.editor_token(), "Bob");
  a.edit(R"({"op":"add_light","position":[0,1,0],"power":-1})", 6);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->at("re").to_number<int>(), 6);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");
  EXPECT_EQ(text(*e, "message"), "power: must be a finite number >= 0 and <= 1e13");
  a.edit(R"({"op":"update_model","id":"m9","position":[0,0,0]})", 7);
  e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "not_found");
  EXPECT_EQ(text(*e, "message"), "id: no model \"m9\"");

  a.edit(R"({"op":"set_ambient","ambient":0.5})", 8);
  auto applied = b.next("applied");
  ASSERT_TRUE(applied);
  EXPECT_EQ(applied->at("op_seq").to_number<int>(), 1);
  EXPECT_FALSE(b.skipped_a("error"));
}

TEST(Edit, BrokenObjIsAnAssetErrorNamingTheLine) {
  tiny_site site;
  site.dir.write("levels/broken.obj", "v 0 0 0\nv 1 0 0\nf 0 1 2\n");
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.edit(R"({"op":"add_model","asset":"broken.obj"})", 1);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "asset_error");
  EXPECT_NE(text(*e, "message").find("line 3"), std::string::npos) << text(*e, "message");
}

TEST(Edit, UndoAndRedoAreAppliedAsNewNumberedOps) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.editor_token(), "Bob");
  a.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  ASSERT_TRUE(b.next("applied"));
  a.edit(R"({"op":"undo"})", 2);
  auto undo = b.next("applied");
  ASSERT_TRUE(undo);
  EXPECT_EQ(undo->at("op_seq").to_number<int>(), 2);
  EXPECT_EQ(text(undo->at("op").as_object(), "op"), "update_model");
  EXPECT_EQ(undo->at("op").at("position"), (json::array{0, 0, 0}));

  a.edit(R"({"op":"redo"})", 3);
  auto redo = b.next("applied");
  ASSERT_TRUE(redo);
  EXPECT_EQ(redo->at("op_seq").to_number<int>(), 3);
  EXPECT_EQ(redo->at("op").at("position"), (json::array{1, 0, 0}));

  a.edit(R"({"op":"redo"})", 4);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "message"), "redo: nothing to redo");

  // Undoing a remove brings the model back under its id.
  a.edit(R"({"op":"remove_model","id":"m1"})", 5);
  ASSERT_TRUE(b.next("applied"));
  a.edit(R"({"op":"undo"})", 6);
  auto back = b.next("applied");
  ASSERT_TRUE(back);
  EXPECT_EQ(text(back->at("op").as_object(), "op"), "add_model");
  EXPECT_EQ(text(back->at("op").as_object(), "id"), "m1");

  // Bob's undo stack is his own: he has made no edit.
  b.edit(R"({"op":"undo"})", 1);
  e = b.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "message"), "undo: nothing to undo");
}

TEST(Edit, AnEditAfterAnUndoClearsTheRedoStack) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.edit(R"({"op":"set_ambient","ambient":0.9})", 1);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"undo"})", 2);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"set_ambient","ambient":0.1})", 3);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"redo"})", 4);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "message"), "redo: nothing to redo");
}

TEST(Edit, UndoIsRefusedWhenSomeoneElseChangedTheModelSince) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  const std::string b_id = b.join(srv.editor_token(), "Bob");
  a.edit(R"({"op":"update_model","id":"m1","color":"#ff0000"})", 1);
  ASSERT_TRUE(b.next("applied"));
  b.edit(R"({"op":"update_model","id":"m1","position":[0,0,-1]})", 1);
  ASSERT_TRUE(a.next("applied"));
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"undo"})", 2);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->at("re").to_number<int>(), 2);
  EXPECT_EQ(text(*e, "code"), "conflict");
  EXPECT_EQ(text(*e, "message"), "m1 was moved by Bob (" + b_id + ") since; undo refused");

  // Bob removes the light Ann added: her undo of the add is refused too.
  a.edit(R"({"op":"add_light","position":[0,2,0]})", 3);
  ASSERT_TRUE(b.next("applied"));  // Bob's own move
  ASSERT_TRUE(b.next("applied"));  // the light
  b.edit(R"({"op":"remove_light","id":"l2"})", 2);
  ASSERT_TRUE(a.next("applied"));  // the light
  ASSERT_TRUE(a.next("applied"));  // Bob's remove
  a.edit(R"({"op":"undo"})", 4);
  e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "message"), "l2 was removed by Bob (" + b_id + ") since; undo refused");
}

TEST(Edit, UndoIsRefusedWhenSomeoneElseChangedTheModelBetweenOwnEdits) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  const std::string b_id = b.join(srv.editor_token(), "Bob");
  a.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", 1);
  ASSERT_TRUE(b.next("applied"));
  b.edit(R"({"op":"update_model","id":"m1","scale":2})", 1);
  ASSERT_TRUE(b.next("applied"));
  a.edit(R"({"op":"update_model","id":"m1","position":[2,0,0]})", 2);
  ASSERT_TRUE(b.next("applied"));
  a.edit(R"({"op":"undo"})", 3);  // Ann's own last edit: fine
  ASSERT_TRUE(b.next("applied"));
  a.edit(R"({"op":"undo"})", 4);  // her first one: Bob scaled m1 after it
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "conflict");
  EXPECT_EQ(text(*e, "message"), "m1 was scaled by Bob (" + b_id + ") since; undo refused");
}

TEST(Edit, AnAddedSpriteWithATargetWalks) {
  tiny_site site;
  {
    render::image img(4, 4);
    for (auto& byte : img.rgba) byte = 255;
    auto png = render::encode_png(img);
    ASSERT_TRUE(png);
    ASSERT_TRUE(render::write_file(site.levels() / "dot.png", *png));
  }
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.settled_brightness();  // the static level: frames stop coming
  a.edit(R"({"op":"add_sprite","texture":"dot.png","position":[-1.5,0,1],"size":[0.5,0.5],
             "target":[1.5,0,1],"speed":2,"loop":true})",
         1);
  auto applied = a.next("applied");
  ASSERT_TRUE(applied);
  EXPECT_EQ(text(applied->at("op").as_object(), "id"), "s1");
  // A walking sprite changes the scene on every tick, so frames keep coming.
  EXPECT_GE(a.frames_within(1s), 5);
}

TEST(Edit, PickingFollowsAddsRemovesAndUndos) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.settled_brightness();
  int seq = 1;
  // The id of the model under the middle of the view, or "" for none.
  auto picked = [&]() -> std::string {
    a.send(json::object{{"type", "pick"}, {"seq", 100 + seq}, {"x", 32}, {"y", 30}});
    auto p = a.next("picked");
    if (!p || !p->at("object").is_object()) return "";
    return text(p->at("object").as_object(), "id");
  };
  auto edit = [&](std::string_view op) {
    a.edit(op, seq++);
    return a.next("applied").has_value();
  };
  EXPECT_EQ(picked(), "m1");
  // A second cube between the camera and the first one.
  ASSERT_TRUE(edit(R"({"op":"add_model","asset":"cube.obj","position":[0,0,1.5],"scale":0.5})"));
  EXPECT_EQ(picked(), "m2");
  ASSERT_TRUE(edit(R"({"op":"remove_model","id":"m1"})"));
  EXPECT_EQ(picked(), "m2");
  ASSERT_TRUE(edit(R"({"op":"undo"})"));
  EXPECT_EQ(picked(), "m2");
  ASSERT_TRUE(edit(R"({"op":"remove_model","id":"m2"})"));
  EXPECT_EQ(picked(), "m1");
}

// The mean of (red - green) over a frame: how red it looks.
double redness(const render::image& img) {
  double sum = 0;
  for (std::size_t i = 0; i < img.rgba.size(); i += 4) sum += double(img.rgba[i]) - double(img.rgba[i + 1]);
  return sum / double(img.pixel_count());
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Edit, TheSelectionIsOutlinedInEveryonesFramesInTheSelectorsColour) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");  // the first colour of the palette, #e6194b: red
  b.join(srv.editor_token(), "Bob");
  auto a_before = a.settled_frame();
  auto b_before = b.settled_frame();
  ASSERT_TRUE(a_before && b_before);
  a.send(json::object{{"type", "select"}, {"seq", 1}, {"id", "m1"}});
  auto a_after = a.settled_frame();
  auto b_after = b.settled_frame();
  ASSERT_TRUE(a_after && b_after);
  EXPECT_GT(redness(*a_after), redness(*a_before) + 3) << redness(*a_before) << " -> " << redness(*a_after);
  EXPECT_GT(redness(*b_after), redness(*b_before) + 3) << redness(*b_before) << " -> " << redness(*b_after);

  // Deselecting takes the outline away.
  a.send(json::object{{"type", "select"}, {"seq", 2}, {"id", nullptr}});
  auto a_clear = a.settled_frame();
  ASSERT_TRUE(a_clear);
  EXPECT_NEAR(redness(*a_clear), redness(*a_before), 0.5);
  EXPECT_FALSE(a.skipped_a("error"));
}

TEST(Edit, SaveLevelWritesTheFileAndKeepsThePreviousBesideIt) {
  tiny_site site;
  const std::string original = read_text(site.levels() / "default.json");
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  const std::string a_id = a.join(srv.editor_token(), "Ann");
  b.join(srv.viewer_token(), "Vi");
  a.edit(R"({"op":"set_ambient","ambient":0.75})", 1);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"save_level"})", 2);
  ASSERT_TRUE(b.next("applied"));  // the ambient light
  auto saved = b.next("applied");
  ASSERT_TRUE(saved);
  EXPECT_EQ(saved->at("op_seq").to_number<int>(), 2);
  EXPECT_EQ(text(*saved, "by"), a_id);
  EXPECT_EQ(text(saved->at("op").as_object(), "op"), "save_level");
  EXPECT_EQ(text(saved->at("op").as_object(), "level"), "default");
  EXPECT_EQ(text(saved->at("op").as_object(), "file"), "default.json");

  EXPECT_EQ(read_text(site.levels() / "default.json.bak"), original);
  auto reread = level::parse_level(read_text(site.levels() / "default.json"), "default.json");
  ASSERT_TRUE(reread);
  EXPECT_EQ(reread->level.ambient, 0.75);
  EXPECT_EQ(reread->level.models.size(), 1u);
  // No temporary is left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(site.levels())) files += e.is_regular_file();
  EXPECT_EQ(files, 3);  // cube.obj, default.json, default.json.bak

  // A viewer cannot save.
  b.edit(R"({"op":"save_level","level":"mine"})", 1);
  auto e = b.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "forbidden");
  EXPECT_FALSE(std::filesystem::exists(site.levels() / "mine.json"));
}

TEST(Edit, SaveRestartAndLoadGiveTheSameSceneAndAByteIdenticalFile) {
  tiny_site site;
  json::value scene;
  std::string bytes;
  {
    test_server srv(site);
    peer a(srv.port());
    a.join(srv.editor_token(), "Ann");
    int seq = 1;
    for (const char* op :
         {R"({"op":"add_light","position":[0.5,2,1],"power":12.5,"color":"#ffd080"})",
          R"({"op":"update_model","id":"m1","position":[0.1,0.2,-0.3],"rotation":[0,33.3,0]})",
          R"({"op":"add_model","asset":"cube.obj","position":[-2,0,0],"scale":[1,2,0.5]})",
          R"({"op":"set_sun","direction":[0.3,-1,0.1],"power":0.4})"}) {
      a.edit(op, seq++);
      ASSERT_TRUE(a.next("applied")) << op;
    }
    a.edit(R"({"op":"save_level","level":"saved"})", seq++);
    auto saved = a.next("applied");
    ASSERT_TRUE(saved);
    EXPECT_EQ(text(saved->at("op").as_object(), "file"), "saved.json");
    peer late(srv.port());
    late.join(srv.viewer_token(), "Late");
    scene = late.welcome.at("scene");
    bytes = read_text(site.levels() / "saved.json");
    ASSERT_FALSE(bytes.empty());
  }
  // A new server on the same folder.
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.edit(R"({"op":"load_level","level":"saved"})", 1);
  auto loaded = a.next("applied");
  ASSERT_TRUE(loaded);
  EXPECT_EQ(text(loaded->at("op").as_object(), "op"), "load_level");
  EXPECT_EQ(loaded->at("op").at("scene"), scene);
  a.edit(R"({"op":"save_level"})", 2);
  auto saved = a.next("applied");
  ASSERT_TRUE(saved);
  EXPECT_EQ(text(saved->at("op").as_object(), "file"), "saved.json");
  EXPECT_EQ(read_text(site.levels() / "saved.json"), bytes);
  EXPECT_EQ(read_text(site.levels() / "saved.json.bak"), bytes);
}

TEST(Edit, LoadLevelReplacesTheSceneForEveryoneAndStartsHistoryAfresh) {
  tiny_site site;
  site.dir.write("levels/dark.json", R"({"format":"roomcast-level","version":1,"name":"dark",
    "models":[{"id":"m1","asset":"cube.obj","position":[0,0,0],"pivot":"origin","color":"#101010"}],
    "ambient":0,"spawn":{"position":[0,0.5,2.5],"yaw":0,"pitch":0}})");
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.editor_token(), "Bob");
  const double before = b.settled_brightness();
  a.edit(R"({"op":"set_ambient","ambient":0.6})", 1);
  ASSERT_TRUE(b.next("applied"));

  a.edit(R"({"op":"load_level","level":"dark"})", 2);
  auto applied = b.next("applied");
  ASSERT_TRUE(applied);
  const json::object& op = applied->at("op").as_object();
  EXPECT_EQ(text(op, "level"), "dark");
  EXPECT_EQ(op.at("scene").at("models").as_array().size(), 1u);
  EXPECT_EQ(op.at("scene").at("lights").as_array().size(), 0u);
  EXPECT_EQ(op.at("scene").at("ambient").to_number<double>(), 0);
  // Everyone is at the new spawn, and the frame shows the dark level. The
  // presence that says so may come before the load's applied, which waits
  // for the disk (docs/durability.md), so it is looked for among the
  // messages skipped on the way too.
  const auto all_at_spawn = [](const json::object& m) {
    if (text(m, "type") != "presence") return false;
    const json::array& people = m.at("participants").as_array();
    return std::all_of(people.begin(), people.end(), [](const json::value& p) {
      return p.at("camera").at("position") == json::value(json::array{0, 0.5, 2.5});
    });
  };
  bool at_spawn = std::any_of(b.skipped.begin(), b.skipped.end(), all_at_spawn);
  for (int i = 0; i < 20 && !at_spawn; ++i) {
    auto presence = b.next("presence");
    ASSERT_TRUE(presence);
    at_spawn = all_at_spawn(*presence);
  }
  EXPECT_TRUE(at_spawn);
  EXPECT_LT(b.settled_brightness(), before - 5);

  // Edits before the load cannot be undone across it.
  a.edit(R"({"op":"undo"})", 3);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "message"), "undo: nothing to undo");

  // A newcomer gets the loaded level.
  peer c(srv.port());
  c.join(srv.viewer_token(), "Cy");
  EXPECT_EQ(c.welcome.at("scene").at("ambient").to_number<double>(), 0);
}

TEST(Edit, AnObjLoadsAsAWholeLevelAndSavesUnderANewName) {
  tiny_site site;
  site.dir.write("levels/assets/box.obj", "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nf 1 2 3\nf 1 3 4\n");
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.edit(R"({"op":"load_level","level":"assets/box.obj"})", 1);
  auto loaded = a.next("applied");
  ASSERT_TRUE(loaded);
  const json::object& scene = loaded->at("op").at("scene").as_object();
  ASSERT_EQ(scene.at("models").as_array().size(), 1u);
  EXPECT_EQ(scene.at("models").at(0).at("asset"), "assets/box.obj");  // as GET /api/assets names it
  EXPECT_GE(scene.at("lights").as_array().size(), 1u);

  // It has no level file yet: saving needs a name.
  a.edit(R"({"op":"save_level"})", 2);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");
  EXPECT_EQ(text(*e, "message"), "level: required: this level came from an OBJ and has no level file yet");

  a.edit(R"({"op":"save_level","level":"boxes"})", 3);
  ASSERT_TRUE(a.next("applied"));
  auto reread = level::read_level_file(site.levels() / "boxes.json", site.levels());
  ASSERT_TRUE(reread) << reread.message();
  ASSERT_EQ(reread->level.models.size(), 1u);
  EXPECT_EQ(reread->level.models[0].asset, "assets/box.obj");  // rebased to the levels folder
  EXPECT_EQ(reread->level.name, "boxes");

  // Edits after the save resolve against the new folder.
  a.edit(R"({"op":"add_model","asset":"assets/box.obj","position":[3,0,0]})", 4);
  ASSERT_TRUE(a.next("applied"));
}

TEST(Edit, LoadAndSaveRefuseBadNamesAndChangeNothing) {
  tiny_site site;
  site.dir.write("levels/broken.json", R"({"format":"roomcast-level","version":1,"name":"b",
    "models":[{"asset":"cube.obj","scale":"big"}]})");
  const std::string original = read_text(site.levels() / "default.json");
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  struct refusal {
    const char* op;
    const char* code;
    const char* message;  // a part of it
  };
  const refusal cases[] = {
      {R"({"op":"load_level"})", "invalid_argument", "level: required"},
      {R"({"op":"load_level","level":7})", "invalid_argument", "level: must be"},
      {R"({"op":"load_level","level":"nope"})", "not_found", "level: no level \"nope\""},
      {R"({"op":"load_level","level":"../default"})", "invalid_argument", "is not a level name"},
      {R"({"op":"load_level","level":"/etc/passwd"})", "invalid_argument", "is not a level name"},
      {R"({"op":"load_level","level":"../../x.obj"})", "invalid_argument", "leaves the levels folder"},
      {R"({"op":"load_level","level":"missing.obj"})", "not_found", "level: no level"},
      {R"({"op":"load_level","level":"broken"})", "invalid_argument", "models[0].scale"},
      {R"({"op":"save_level","level":"../up"})", "invalid_argument", "is not a level name"},
      {R"({"op":"save_level","level":"a/b"})", "invalid_argument", "is not a level name"},
      {R"({"op":"save_level","level":".hidden"})", "invalid_argument", "is not a level name"},
      {R"({"op":"save_level","level":""})", "invalid_argument", "is not a level name"},
      {R"({"op":"save_level","level":false})", "invalid_argument", "level: must be a level name"},
  };
  int seq = 1;
  for (const refusal& c : cases) {
    a.edit(c.op, seq);
    auto e = a.next("error");
    ASSERT_TRUE(e) << c.op;
    EXPECT_EQ(e->at("re").to_number<int>(), seq) << c.op;
    EXPECT_EQ(text(*e, "code"), c.code) << c.op;
    EXPECT_NE(text(*e, "message").find(c.message), std::string::npos) << c.op << ": " << text(*e, "message");
    ++seq;
  }
  EXPECT_FALSE(a.skipped_a("applied"));
  EXPECT_EQ(read_text(site.levels() / "default.json"), original);
  EXPECT_FALSE(std::filesystem::exists(site.levels() / "up.json"));
  EXPECT_FALSE(std::filesystem::exists(site.dir.path() / "up.json"));
  // The session still has its level.
  peer b(srv.port());
  b.join(srv.viewer_token(), "Vi");
  EXPECT_EQ(b.welcome.at("scene").at("models").as_array().size(), 1u);
}

// How far apart two frames of one size are: the mean absolute difference of
// their colour channels (0..255).
double difference(const render::image& a, const render::image& b) {
  if (a.rgba.size() != b.rgba.size()) return 255;
  double sum = 0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
    if (i % 4 != 3) sum += std::abs(double(a.rgba[i]) - double(b.rgba[i]));
  return sum / (3.0 * double(a.pixel_count()));
}

void write_dot_png(const tiny_site& site) {
  render::image img(4, 4);
  for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
    img.rgba[i] = 255;
    img.rgba[i + 1] = 40;
    img.rgba[i + 2] = 40;
    img.rgba[i + 3] = 255;
  }
  auto png = render::encode_png(img);
  ASSERT_TRUE(png);
  ASSERT_TRUE(render::write_file(site.levels() / "dot.png", *png));
}

TEST(Edit, EveryOpIsBroadcastToTheOtherClientAndChangesItsNextFrame) {
  tiny_site site;
  write_dot_png(site);
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  const std::string a_id = a.join(srv.editor_token(), "Ann");
  b.join(srv.viewer_token(), "Vi");
  auto frame = b.settled_frame();
  ASSERT_TRUE(frame);
  const char* ops[] = {
      R"({"op":"add_model","asset":"cube.obj","position":[0.8,0,1],"scale":0.4,"color":"#30a030"})",
      R"({"op":"update_model","id":"m2","position":[-0.8,0,1],"rotation":[0,45,0]})",
      R"({"op":"remove_model","id":"m2"})",
      R"({"op":"add_light","position":[0,0.6,1.8],"power":20,"color":"#ff8080"})",
      R"({"op":"update_light","id":"l2","power":3})",
      R"({"op":"remove_light","id":"l2"})",
      R"({"op":"set_sun","direction":[0,-1,-1],"power":1,"color":"#8080ff"})",
      R"({"op":"set_ambient","ambient":0.8})",
      R"({"op":"add_sprite","texture":"dot.png","position":[0.5,0,1.5],"size":[0.4,0.4]})",
      R"({"op":"update_sprite","id":"s1","position":[-0.5,0.2,1.5],"size":[0.6,0.3]})",
      R"({"op":"remove_sprite","id":"s1"})",
  };
  int seq = 1, op_seq = 0;
  for (const char* op : ops) {
    a.edit(op, seq++);
    auto mine = a.next("applied");
    auto theirs = b.next("applied");
    ASSERT_TRUE(mine && theirs) << op;
    EXPECT_EQ(theirs->at("op_seq").to_number<int>(), ++op_seq) << op;
    EXPECT_EQ(text(*theirs, "by"), a_id);
    EXPECT_EQ(theirs->at("op"), mine->at("op")) << op;
    auto next = b.settled_frame();
    ASSERT_TRUE(next) << op;
    EXPECT_GT(difference(*frame, *next), 0.2) << op;
    frame = std::move(next);
  }
  // The scene a newcomer gets is the result of them all.
  peer c(srv.port());
  c.join(srv.viewer_token(), "Cy");
  const json::object& scene = c.welcome.at("scene").as_object();
  EXPECT_EQ(scene.at("models").as_array().size(), 1u);
  EXPECT_EQ(scene.at("lights").as_array().size(), 1u);
  EXPECT_EQ(scene.at("sprites").as_array().size(), 0u);
  EXPECT_EQ(scene.at("ambient").to_number<double>(), 0.8);
  EXPECT_EQ(scene.at("sun").at("color"), "#8080ff");
}

TEST(Edit, EachKindOfBadFieldIsRefusedOverTheWireAndLeavesTheSceneAlone) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.viewer_token(), "Vi");
  const json::value scene = b.welcome.at("scene");
  struct refusal {
    const char* op;
    const char* code;
    const char* message;
  };
  const refusal cases[] = {
      // wrong type
      {R"({"op":"update_model","id":"m1","position":"here"})", "invalid_argument",
       "position: expected [x,y,z]"},
      {R"({"op":"update_light","id":"l1","power":"lots"})", "invalid_argument", "power: expected a number"},
      // infinite (JSON has no NaN: 1e999 is the closest a client can send)
      {R"({"op":"update_model","id":"m1","scale":[1,1e999,1]})", "invalid_argument", "scale[1]: must be"},
      {R"({"op":"set_sun","power":-1e999})", "invalid_argument", "power: must be a finite number"},
      // out of range
      {R"({"op":"set_ambient","ambient":1.5})", "invalid_argument", "ambient: must be in 0..1"},
      {R"({"op":"add_light","position":[0,1,2e7]})", "invalid_argument", "position[2]: must be"},
      // unknown id
      {R"({"op":"remove_model","id":"m77"})", "not_found", "id: no model \"m77\""},
      {R"({"op":"update_sprite","id":"s3","speed":2})", "not_found", "id: no sprite \"s3\""},
      // missing field
      {R"({"op":"add_model"})", "invalid_argument", "asset: required"},
      {R"({"op":"update_light","power":2})", "invalid_argument", "id: required"},
  };
  int seq = 1;
  for (const refusal& c : cases) {
    // As written, not parsed and serialized here: 1e999 must reach the server.
    a.send_raw(R"({"type":"edit","seq":)" + std::to_string(seq) + "," + std::string(c.op + 1));
    auto e = a.next("error");
    ASSERT_TRUE(e) << c.op;
    ASSERT_TRUE(e->contains("re")) << c.op << ": " << json::serialize(*e);
    EXPECT_EQ(e->at("re").to_number<int>(), seq) << c.op;
    EXPECT_EQ(text(*e, "code"), c.code) << c.op;
    EXPECT_NE(text(*e, "message").find(c.message), std::string::npos) << c.op << ": " << text(*e, "message");
    ++seq;
  }
  // NaN itself is not JSON: the message is refused as a whole.
  a.send_raw(R"({"type":"edit","seq":99,"op":"set_ambient","ambient":NaN})");
  auto bad = a.next("error");
  ASSERT_TRUE(bad);
  EXPECT_EQ(text(*bad, "code"), "bad_json");

  EXPECT_FALSE(a.skipped_a("applied"));
  EXPECT_FALSE(b.skipped_a("applied"));
  peer c(srv.port());
  c.join(srv.viewer_token(), "Cy");
  EXPECT_EQ(c.welcome.at("scene"), scene);
  EXPECT_EQ(c.welcome.at("op_seq").to_number<int>(), 0);
}

TEST(Edit, ARunOfUpdatesOfOneObjectUndoesAsOneStep) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.editor_token(), "Bob");
  int seq = 1;
  for (double x : {0.1, 0.2, 0.3, 0.4}) {  // a field dragged
    a.send(json::object{{"type", "edit"},
                        {"seq", seq++},
                        {"op", "update_model"},
                        {"id", "m1"},
                        {"position", json::array{x, 0, 0}}});
    ASSERT_TRUE(a.next("applied"));
  }
  a.edit(R"({"op":"update_light","id":"l1","power":9})", seq++);  // another object: a step of its own
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"undo"})", seq++);
  auto undo = a.next("applied");
  ASSERT_TRUE(undo);
  EXPECT_EQ(text(undo->at("op").as_object(), "op"), "update_light");
  a.edit(R"({"op":"undo"})", seq++);
  undo = a.next("applied");
  ASSERT_TRUE(undo);
  EXPECT_EQ(undo->at("op").at("position"), (json::array{0, 0, 0}));  // before the whole drag
  a.edit(R"({"op":"undo"})", seq++);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "message"), "undo: nothing to undo");

  // Someone else's change in between splits the run.
  a.edit(R"({"op":"update_model","id":"m1","position":[1,0,0]})", seq++);
  ASSERT_TRUE(a.next("applied"));
  b.edit(R"({"op":"update_model","id":"m1","color":"#00ff00"})", 1);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"update_model","id":"m1","position":[2,0,0]})", seq++);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"undo"})", seq++);
  undo = a.next("applied");
  ASSERT_TRUE(undo);
  EXPECT_EQ(undo->at("op").at("position"), (json::array{1, 0, 0}));
  EXPECT_EQ(undo->at("op").at("color"), "#00ff00");
}

TEST(Edit, UndoOfARemovePutsTheObjectBackAtItsPlaceInTheList) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.edit(R"({"op":"add_light","position":[0,2,0]})", 1);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"remove_light","id":"l1"})", 2);
  ASSERT_TRUE(a.next("applied"));
  a.edit(R"({"op":"undo"})", 3);
  auto back = a.next("applied");
  ASSERT_TRUE(back);
  EXPECT_EQ(text(back->at("op").as_object(), "id"), "l1");
  EXPECT_EQ(back->at("op").at("index").to_number<int>(), 0);  // before l2, where it was
}

TEST(Edit, ViewerEditIsForbiddenAndChangesNothing) {
  tiny_site site;
  test_server srv(site);
  peer viewer(srv.port()), editor(srv.port());
  viewer.join(srv.viewer_token(), "Vi");
  editor.join(srv.editor_token(), "Ed");
  viewer.edit(R"({"op":"remove_model","id":"m1"})", 9);
  auto e = viewer.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "forbidden");
  EXPECT_EQ(e->at("re").to_number<int>(), 9);
  editor.edit(R"({"op":"undo"})", 1);
  ASSERT_TRUE(editor.next("error"));
  EXPECT_FALSE(editor.skipped_a("applied"));
}

}  // namespace
}  // namespace roomcast::server
