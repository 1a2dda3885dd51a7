#include "level/edit_ops.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <boost/json.hpp>

#include "codecs/image_encoders.hpp"
#include "level/restore_ops.hpp"
#include "renderer/image.hpp"
#include "renderer/image_io.hpp"
#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace json = boost::json;
using roomcast::test::temp_dir;

constexpr const char* cube_obj =
    "v -0.5 0 -0.5\nv 0.5 0 -0.5\nv 0.5 1 -0.5\nv -0.5 1 -0.5\n"
    "v -0.5 0 0.5\nv 0.5 0 0.5\nv 0.5 1 0.5\nv -0.5 1 0.5\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 5 8 4\nf 2 3 7 6\nf 4 8 7 3\nf 1 2 6 5\n";

// A level of two models, a light and a walking sprite, with its assets in a
// temporary folder; each test applies ops to it.
class EditOps : public ::testing::Test {
 protected:
  EditOps() : assets_(write_assets(dir_).path()), ctx_{assets_, assets_.root()} {
    model_doc a;
    a.id = "m1";
    a.asset = "cube.obj";
    model_doc b = a;
    b.id = "m2";
    b.position = {2, 0, 0};
    level_.models = {a, b};
    light_doc l;
    l.id = "l1";
    l.position = {0, 3, 0};
    level_.lights = {l};
    sprite_doc s;
    s.id = "s1";
    s.texture = "dot.png";
    s.position = {-1, 0, 0};
    s.target = vec3{1, 0, 0};
    s.loop = true;
    level_.sprites = {s};
    level_.ambient = 0.25;
    ids_.observe(level_);
  }

  static const temp_dir& write_assets(const temp_dir& dir) {
    dir.write("cube.obj", cube_obj);
    dir.write("broken.obj", "v 0 0 0\nv 1 0 0\nf 0 1 2\n");
    render::image img(4, 4);
    for (auto& byte : img.rgba) byte = 255;
    auto png = render::encode_png(img);
    if (png) render::write_file(dir.path() / "dot.png", *png);
    return dir;
  }

  edit_result apply(const json::object& op, bool trusted = false) {
    return apply_edit(level_, op, ids_, ctx_, trusted);
  }
  edit_result apply(std::string_view op_json, bool trusted = false) {
    return apply(json::parse(op_json).as_object(), trusted);
  }

  // The op applied; a test failure (and an empty result) when it was refused.
  applied_edit ok(std::string_view op_json) {
    edit_result r = apply(op_json);
    if (auto* f = std::get_if<edit_failure>(&r)) {
      ADD_FAILURE() << op_json << " refused: " << f->message;
      return {};
    }
    return std::get<applied_edit>(std::move(r));
  }

  edit_failure refused(const json::object& op) {
    edit_result r = apply(op);
    if (auto* a = std::get_if<applied_edit>(&r)) {
      ADD_FAILURE() << json::serialize(op) << " applied: " << json::serialize(a->op);
      return {};
    }
    return std::get<edit_failure>(r);
  }

  temp_dir dir_;
  asset_store assets_;
  edit_context ctx_;
  level_doc level_;
  id_counters ids_;
};

// Restore's batch, applied, gives the level it was made for exactly, also
// where that level's objects hold the defaults a file leaves out (no name,
// group, texture; not frozen; casting shadows) and the current ones do not.
TEST_F(EditOps, ARestoreBatchTakesBackEveryFieldAFileLeavesOut) {
  level_doc now = level_;
  now.models[0].name = "Table";
  now.models[0].group = "Set";
  now.models[0].frozen = true;
  now.models[0].cast_shadows = false;
  now.models[0].texture = "dot.png";
  now.lights[0].name = "Lamp";
  now.lights[0].group = "Set";
  now.sprites[0].name = "Ann";
  now.sprites[0].frozen = true;
  const json::object batch{{"op", "batch"}, {"ops", restore_ops(now, level_)}};
  edit_result r = apply_edit(now, batch, ids_, ctx_, true);
  ASSERT_TRUE(std::holds_alternative<applied_edit>(r)) << std::get<edit_failure>(r).message;
  EXPECT_EQ(std::get<applied_edit>(r).level, level_);
}

TEST_F(EditOps, AddModelAssignsAFreshIdAndReportsEveryField) {
  const applied_edit a = ok(R"({"op":"add_model","asset":"cube.obj","position":[1,0,-2],"scale":2})");
  EXPECT_EQ(a.op.at("op"), "add_model");
  EXPECT_EQ(a.op.at("id"), "m3");
  EXPECT_EQ(a.op.at("scale"), (json::array{2, 2, 2}));
  EXPECT_EQ(a.op.at("position"), (json::array{1, 0, -2}));
  EXPECT_EQ(a.op.at("rotation"), (json::array{0, 0, 0}));
  EXPECT_EQ(a.op.at("color"), "#c8c8c8");
  EXPECT_EQ(a.op.at("pivot"), "base");
  EXPECT_EQ(a.op.at("backface_cull"), false);
  ASSERT_EQ(a.level.models.size(), 3u);
  EXPECT_EQ(a.level.models[2].id, "m3");
  EXPECT_EQ(a.level.models[2].scale, (vec3{2, 2, 2}));
  EXPECT_EQ(a.inverse, (json::object{{"op", "remove_model"}, {"id", "m3"}}));
  EXPECT_EQ(a.changes.front().target, "m3");
}

TEST_F(EditOps, EveryOpAppliesAndItsInverseRestoresTheDocumentExactly) {
  const char* ops[] = {
      R"({"op":"add_model","asset":"cube.obj","rotation":[0,90,0],"color":"#c0a080","pivot":"center","backface_cull":true})",
      R"({"op":"update_model","id":"m1","position":[1,2,3],"scale":[1,2,3]})",
      R"({"op":"update_model","id":"m2","color":"#102030","pivot":"origin"})",
      R"({"op":"update_model","id":"m2","cast_shadows":false})",
      R"({"op":"update_model","id":"m2","name":"Table"})",
      R"({"op":"remove_model","id":"m1"})",
      R"({"op":"add_light","position":[0,1,0],"power":2.5,"color":"#ff0000"})",
      R"({"op":"update_light","id":"l1","position":[5,5,5]})",
      R"({"op":"update_light","id":"l1","name":"Lamp"})",
      R"({"op":"remove_light","id":"l1"})",
      R"({"op":"set_sun","direction":[1,-1,0],"power":0.5})",
      R"({"op":"set_sun"})",
      R"({"op":"set_ambient","ambient":0.75})",
      R"({"op":"add_sprite","texture":"dot.png","position":[0,0,1],"size":[0.5,2],"target":[0,0,5],"speed":2,"loop":true,"billboard":false,"yaw":45})",
      R"({"op":"update_sprite","id":"s1","target":null})",
      R"({"op":"update_sprite","id":"s1","speed":3,"yaw":10})",
      R"({"op":"update_sprite","id":"s1","name":"Ann"})",
      R"({"op":"remove_sprite","id":"s1"})",
      R"({"op":"update_model","id":"m1","group":"Table","frozen":true})",
      R"({"op":"update_light","id":"l1","frozen":true})",
      R"({"op":"update_sprite","id":"s1","group":"Walkers"})",
      R"({"op":"group","ids":["m1","m2","l1"],"group":"Table"})",
      R"({"op":"batch","ops":[{"op":"group","ids":["m1"],"group":"A"},{"op":"group","ids":["m1","m2","s1"],"group":"B"}]})",
  };
  for (const char* op : ops) {
    SCOPED_TRACE(op);
    const applied_edit a = ok(op);
    EXPECT_NE(a.level, level_);
    edit_result back = apply_edit(a.level, a.inverse, ids_, ctx_, true);
    ASSERT_TRUE(std::holds_alternative<applied_edit>(back)) << std::get<edit_failure>(back).message;
    const applied_edit& undone = std::get<applied_edit>(back);
    EXPECT_EQ(undone.level, level_);
    // The inverse of the inverse (a redo) gives the edited document again.
    edit_result again = apply_edit(undone.level, undone.inverse, ids_, ctx_, true);
    ASSERT_TRUE(std::holds_alternative<applied_edit>(again)) << std::get<edit_failure>(again).message;
    EXPECT_EQ(std::get<applied_edit>(again).level, a.level);
  }
}

// group puts every object it names in one group; its inverse puts each back
// in the group it came from, one group op per old group.
TEST_F(EditOps, GroupSetsTheGroupOfEachObjectAndItsInverseRestoresEachOne) {
  level_.models[1].group = "Old";
  const applied_edit a = ok(R"({"op":"group","ids":["m1","m2","l1","m1"],"group":"Table"})");
  EXPECT_EQ(a.level.models[0].group, "Table");
  EXPECT_EQ(a.level.models[1].group, "Table");
  EXPECT_EQ(a.level.lights[0].group, "Table");
  EXPECT_EQ(a.level.sprites[0].group, "");
  EXPECT_EQ(a.op, json::parse(R"({"op":"group","ids":["m1","m2","l1"],"group":"Table"})").as_object());
  EXPECT_EQ(a.inverse, json::parse(R"({"op":"batch","ops":[{"op":"group","ids":["m1","l1"],"group":""},
                                       {"op":"group","ids":["m2"],"group":"Old"}]})")
                           .as_object());
  ASSERT_EQ(a.changes.size(), 3u);
  EXPECT_EQ(a.changes[1].target, "m2");
  EXPECT_EQ(a.changes[1].verb, "grouped");
  const applied_edit out = ok(R"({"op":"group","ids":["m2"],"group":""})");
  EXPECT_EQ(out.level.models[1].group, "");
  EXPECT_EQ(out.changes.at(0).verb, "ungrouped");
  EXPECT_EQ(out.inverse, json::parse(R"({"op":"group","ids":["m2"],"group":"Old"})").as_object());

  const std::pair<const char*, const char*> refused[] = {
      {R"({"op":"group","group":"T"})", "ids: required"},
      {R"({"op":"group","ids":[],"group":"T"})", "ids: expected an array of 1..1000 object ids"},
      {R"({"op":"group","ids":["m1",3],"group":"T"})", "ids: expected an array of non-empty strings"},
      {R"({"op":"group","ids":["m1"]})",
       "group: required, a string (\"\" takes the objects out of their group)"},
      {R"({"op":"group","ids":["m1"],"group":null})",
       "group: required, a string (\"\" takes the objects out of their group)"},
  };
  for (const auto& [op, message] : refused) {
    const edit_result r = apply(op);
    ASSERT_TRUE(std::holds_alternative<edit_failure>(r)) << op;
    EXPECT_EQ(std::get<edit_failure>(r).code, edit_error::invalid_argument) << op;
    EXPECT_EQ(std::get<edit_failure>(r).message, message) << op;
  }
  const edit_result missing = apply(R"({"op":"group","ids":["m1","m9"],"group":"T"})");
  ASSERT_TRUE(std::holds_alternative<edit_failure>(missing));
  EXPECT_EQ(std::get<edit_failure>(missing).code, edit_error::not_found);
  EXPECT_EQ(std::get<edit_failure>(missing).message, "ids: no object \"m9\"");
  const edit_result long_name =
      apply(R"({"op":"group","ids":["m1"],"group":")" + std::string(65, 'g') + "\"}");
  ASSERT_TRUE(std::holds_alternative<edit_failure>(long_name));
  EXPECT_EQ(std::get<edit_failure>(long_name).message, "group: at most 64 bytes");
}

TEST_F(EditOps, InvalidFieldsAreRefusedNamingTheFieldAndTheRule) {
  struct bad_case {
    const char* op;
    edit_error code;
    const char* message;
  };
  const bad_case cases[] = {
      {R"({"type":"edit"})", edit_error::invalid_argument, "op: required"},
      {R"({"op":7})", edit_error::invalid_argument, "op: expected a string"},
      {R"({"op":"fly"})", edit_error::invalid_argument, "op: unknown op \"fly\""},
      {R"({"op":"add_model"})", edit_error::invalid_argument, "asset: required"},
      {R"({"op":"add_model","asset":5})", edit_error::invalid_argument,
       "asset: expected a non-empty path string"},
      {R"({"op":"add_model","asset":"../x.obj"})", edit_error::invalid_argument,
       "asset: \"../x.obj\" leaves the levels folder"},
      {R"({"op":"add_model","asset":"cube.obj","position":[0,1e999,0]})", edit_error::invalid_argument,
       "position[1]: must be a finite number within -1e6..1e6"},
      {R"({"op":"add_model","asset":"cube.obj","position":[0,2e6,0]})", edit_error::invalid_argument,
       "position[1]: must be a finite number within -1e6..1e6"},
      {R"({"op":"add_model","asset":"cube.obj","position":[0,"a",0]})", edit_error::invalid_argument,
       "position[1]: expected a number"},
      {R"({"op":"add_model","asset":"cube.obj","scale":0})", edit_error::invalid_argument,
       "scale: must be a non-zero finite number within -1e4..1e4"},
      {R"({"op":"add_model","asset":"cube.obj","scale":"big"})", edit_error::invalid_argument,
       "scale: expected a number or [x,y,z]"},
      {R"({"op":"add_model","asset":"cube.obj","color":"red"})", edit_error::invalid_argument,
       "color: expected \"#rrggbb\""},
      {R"({"op":"add_model","asset":"cube.obj","pivot":"top"})", edit_error::invalid_argument,
       "pivot: expected \"base\", \"center\" or \"origin\""},
      {R"({"op":"add_model","asset":"cube.obj","backface_cull":1})", edit_error::invalid_argument,
       "backface_cull: expected true or false"},
      {R"({"op":"update_model","position":[0,0,0]})", edit_error::invalid_argument, "id: required"},
      {R"({"op":"update_model","id":7})", edit_error::invalid_argument, "id: expected a non-empty string"},
      {R"({"op":"update_model","id":"m9","position":[0,0,0]})", edit_error::not_found, "id: no model \"m9\""},
      {R"({"op":"update_model","id":"m1","rotation":[0,0]})", edit_error::invalid_argument,
       "rotation: expected [x,y,z]"},
      {R"({"op":"update_model","id":"m1","rotation":[0,1e999,0]})", edit_error::invalid_argument,
       "rotation[1]: must be a finite number within -1e6..1e6"},
      {R"({"op":"remove_model","id":"l1"})", edit_error::not_found, "id: no model \"l1\""},
      {R"({"op":"remove_model"})", edit_error::invalid_argument, "id: required"},
      {R"({"op":"add_light"})", edit_error::invalid_argument, "position: required"},
      {R"({"op":"add_light","position":[0,1,0],"power":-1})", edit_error::invalid_argument,
       "power: must be a finite number >= 0 and <= 1e13"},
      {R"({"op":"add_light","position":[0,1,0],"power":1e999})", edit_error::invalid_argument,
       "power: must be a finite number >= 0 and <= 1e13"},
      {R"({"op":"add_light","position":"up"})", edit_error::invalid_argument, "position: expected [x,y,z]"},
      {R"({"op":"update_light","id":"l1","color":"#12345"})", edit_error::invalid_argument,
       "color: expected \"#rrggbb\""},
      {R"({"op":"update_light","id":"l2","power":1})", edit_error::not_found, "id: no light \"l2\""},
      {R"({"op":"remove_light","id":"m1"})", edit_error::not_found, "id: no light \"m1\""},
      {R"({"op":"set_sun","direction":[0,0,0]})", edit_error::invalid_argument,
       "direction: must not be [0,0,0]"},
      {R"({"op":"set_sun","power":"x"})", edit_error::invalid_argument, "power: expected a number"},
      {R"({"op":"set_sun","direction":[0,-1e999,0]})", edit_error::invalid_argument,
       "direction[1]: must be a finite number within -1e6..1e6"},
      {R"({"op":"set_ambient"})", edit_error::invalid_argument, "ambient: required"},
      {R"({"op":"set_ambient","ambient":2})", edit_error::invalid_argument, "ambient: must be in 0..1"},
      {R"({"op":"set_ambient","ambient":"dim"})", edit_error::invalid_argument, "ambient: expected a number"},
      {R"({"op":"add_sprite","position":[0,0,0]})", edit_error::invalid_argument, "texture: required"},
      {R"({"op":"add_sprite","texture":"dot.png"})", edit_error::invalid_argument, "position: required"},
      {R"({"op":"add_sprite","texture":"dot.png","position":[0,0,0],"size":[1]})",
       edit_error::invalid_argument, "size: expected [w,h]"},
      {R"({"op":"add_sprite","texture":"dot.png","position":[0,0,0],"size":[1,0]})",
       edit_error::invalid_argument, "size[1]: must be > 0 and <= 1e4"},
      {R"({"op":"add_sprite","texture":"dot.png","position":[0,0,0],"speed":-1})",
       edit_error::invalid_argument, "speed: must be in 0..1000"},
      {R"({"op":"add_sprite","texture":"nope.png","position":[0,0,0]})", edit_error::asset_error, nullptr},
      {R"({"op":"add_sprite","texture":"/dot.png","position":[0,0,0]})", edit_error::invalid_argument,
       nullptr},
      {R"({"op":"add_sprite","texture":"../dot.png","position":[0,0,0]})", edit_error::invalid_argument,
       "texture: \"../dot.png\" leaves the levels folder"},
      {R"({"op":"add_model","asset":"broken.obj"})", edit_error::asset_error, nullptr},
      {R"({"op":"update_sprite","id":"s1","loop":"yes"})", edit_error::invalid_argument,
       "loop: expected true or false"},
      {R"({"op":"update_sprite","id":"s1","yaw":1e999})", edit_error::invalid_argument,
       "yaw: must be a finite number within -1e6..1e6"},
      {R"({"op":"update_sprite","id":"s1","target":[0,0]})", edit_error::invalid_argument,
       "target: expected [x,y,z]"},
      {R"({"op":"update_sprite","id":"s7","speed":1})", edit_error::not_found, "id: no sprite \"s7\""},
      {R"({"op":"remove_sprite","id":"s9"})", edit_error::not_found, "id: no sprite \"s9\""},
      {R"({"op":"add_model","asset":"missing.obj"})", edit_error::asset_error, nullptr},
  };
  const level_doc before = level_;
  for (const bad_case& c : cases) {
    SCOPED_TRACE(c.op);
    const edit_failure f = refused(json::parse(c.op).as_object());
    EXPECT_EQ(f.code, c.code);
    if (c.message) {
      EXPECT_EQ(f.message, c.message);
    }
  }
  EXPECT_EQ(level_, before);
  // No refused add used up an id.
  EXPECT_EQ(ok(R"({"op":"add_light","position":[0,0,0]})").op.at("id"), "l2");
}

TEST_F(EditOps, NanIsRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const edit_failure f =
      refused(json::object{{"op", "add_light"}, {"position", json::array{0, 1, 0}}, {"power", nan}});
  EXPECT_EQ(f.code, edit_error::invalid_argument);
  EXPECT_EQ(f.message, "power: must be a finite number >= 0 and <= 1e13");
  const edit_failure g =
      refused(json::object{{"op", "update_model"}, {"id", "m1"}, {"position", json::array{nan, 0, 0}}});
  EXPECT_EQ(g.message, "position[0]: must be a finite number within -1e6..1e6");
}

TEST_F(EditOps, BrokenObjIsAnAssetErrorNamingTheLine) {
  const edit_failure f = refused(json::parse(R"({"op":"add_model","asset":"broken.obj"})").as_object());
  EXPECT_EQ(f.code, edit_error::asset_error);
  EXPECT_EQ(f.message.rfind("asset: ", 0), 0u) << f.message;
  EXPECT_NE(f.message.find("line 3"), std::string::npos) << f.message;
}

TEST_F(EditOps, IdsAreNeverReusedAfterARemove) {
  applied_edit a = ok(R"({"op":"add_model","asset":"cube.obj"})");
  EXPECT_EQ(a.op.at("id"), "m3");
  level_ = a.level;
  level_ = ok(R"({"op":"remove_model","id":"m3"})").level;
  EXPECT_EQ(ok(R"({"op":"add_model","asset":"cube.obj"})").op.at("id"), "m4");
}

TEST_F(EditOps, CountersStayAboveEveryIdSeen) {
  id_counters ids;
  level_doc level;
  model_doc odd;
  odd.id = "l7";  // a model whose id looks like a light's
  odd.asset = "cube.obj";
  model_doc high = odd;
  high.id = "m41";
  level.models = {odd, high};
  ids.observe(level);
  EXPECT_EQ(ids.next('m', level), "m42");
  EXPECT_EQ(ids.next('l', level), "l8");
  EXPECT_EQ(ids.next('s', level), "s1");
  EXPECT_EQ(ids.next('s', level), "s2");
}

TEST_F(EditOps, UpdateChangesOnlyTheGivenFields) {
  const applied_edit a = ok(R"({"op":"update_model","id":"m2","rotation":[0,45,0]})");
  model_doc want = level_.models[1];
  want.rotation = {0, 45, 0};
  EXPECT_EQ(a.level.models[1], want);
  EXPECT_EQ(a.level.models[0], level_.models[0]);
  EXPECT_EQ(a.op.at("position"), (json::array{2, 0, 0}));  // the full new values
  EXPECT_EQ(a.op.at("rotation"), (json::array{0, 45, 0}));
  EXPECT_EQ(a.inverse.at("rotation"), (json::array{0, 0, 0}));
  EXPECT_EQ(a.changes.front().verb, "rotated");
  EXPECT_EQ(ok(R"({"op":"update_model","id":"m2","position":[0,0,1]})").changes.front().verb, "moved");
}

TEST_F(EditOps, UpdateSpriteTargetNullStopsIt) {
  const applied_edit a = ok(R"({"op":"update_sprite","id":"s1","target":null})");
  EXPECT_FALSE(a.level.sprites[0].target);
  EXPECT_TRUE(a.op.at("target").is_null());
  EXPECT_EQ(a.inverse.at("target"), (json::array{1, 0, 0}));
  // Without the field the target stays.
  EXPECT_TRUE(ok(R"({"op":"update_sprite","id":"s1","speed":4})").level.sprites[0].target);
}

TEST_F(EditOps, UpdateModelTextureSetsItAndItsInverseTakesItOff) {
  const level_doc before = level_;
  const applied_edit set = ok(R"({"op":"update_model","id":"m1","texture":"dot.png"})");
  EXPECT_EQ(set.level.models[0].texture, "dot.png");
  EXPECT_EQ(set.op.at("texture"), "dot.png");
  EXPECT_TRUE(set.inverse.at("texture").is_null());
  EXPECT_EQ(set.changes.front().verb, "changed");

  // The inverse, applied to the document after, gives back the one before.
  level_ = set.level;
  const applied_edit undo = ok(json::serialize(set.inverse));
  EXPECT_EQ(undo.level, before);
  EXPECT_TRUE(undo.op.at("texture").is_null());
  EXPECT_EQ(undo.inverse.at("texture"), "dot.png");

  // A move keeps the texture and says nothing of it to clear.
  const applied_edit moved = ok(R"({"op":"update_model","id":"m1","position":[1,0,0]})");
  EXPECT_EQ(moved.level.models[0].texture, "dot.png");
  EXPECT_EQ(moved.op.at("texture"), "dot.png");
}

TEST_F(EditOps, ModelTextureThatCannotBeHadIsRefused) {
  dir_.write("not_an_image.png", "this is no PNG");
  struct bad_case {
    const char* op;
    edit_error code;
    const char* starts;
  };
  const bad_case cases[] = {
      {R"({"op":"update_model","id":"m1","texture":3})", edit_error::invalid_argument,
       "texture: expected a path to a .png, .jpg or .jpeg image"},
      {R"({"op":"update_model","id":"m1","texture":"cube.obj"})", edit_error::invalid_argument,
       "texture: expected a path"},
      {R"({"op":"update_model","id":"m1","texture":"../x.png"})", edit_error::invalid_argument,
       "texture: \"../x.png\" leaves the levels folder"},
      {R"({"op":"update_model","id":"m1","texture":"gone.png"})", edit_error::asset_error, "texture: "},
      {R"({"op":"update_model","id":"m1","texture":"not_an_image.png"})", edit_error::asset_error,
       "texture: "},
      {R"({"op":"add_model","asset":"cube.obj","texture":"gone.jpg"})", edit_error::asset_error, "texture: "},
  };
  for (const bad_case& c : cases) {
    const edit_failure f = refused(json::parse(c.op).as_object());
    EXPECT_EQ(f.code, c.code) << c.op << ": " << f.message;
    EXPECT_EQ(f.message.rfind(c.starts, 0), 0u) << c.op << ": " << f.message;
  }
  EXPECT_TRUE(level_.models[0].texture.empty());
}

TEST_F(EditOps, UnknownFieldsAreIgnored) {
  const applied_edit a =
      ok(R"({"type":"edit","seq":4,"op":"add_light","position":[0,1,0],"bogus":1,"id":"l9"})");
  EXPECT_FALSE(a.op.contains("bogus"));
  EXPECT_FALSE(a.op.contains("seq"));
  EXPECT_EQ(a.op.at("id"), "l2");  // a client cannot choose the id
  EXPECT_EQ(a.op.at("power"), 5);
}

TEST_F(EditOps, OnlyAnUndoMayChooseIdsOrRemoveTheSun) {
  level_.sun = sun_doc{};
  EXPECT_TRUE(ok(R"({"op":"set_sun","remove":true})").level.sun);
  edit_result r = apply(R"({"op":"set_sun","remove":true})", true);
  ASSERT_TRUE(std::holds_alternative<applied_edit>(r));
  EXPECT_FALSE(std::get<applied_edit>(r).level.sun);
  r = apply(R"({"op":"add_light","id":"l5","index":0,"position":[0,1,0]})", true);
  ASSERT_TRUE(std::holds_alternative<applied_edit>(r));
  EXPECT_EQ(std::get<applied_edit>(r).level.lights.front().id, "l5");
}

TEST_F(EditOps, SetSunWithoutASunStartsFromTheDefaults) {
  const applied_edit a = ok(R"({"op":"set_sun","power":0.5})");
  ASSERT_TRUE(a.level.sun);
  EXPECT_EQ(a.level.sun->direction, (vec3{0, -1, 0}));
  EXPECT_EQ(a.level.sun->power, 0.5);
  EXPECT_EQ(a.inverse, (json::object{{"op", "set_sun"}, {"remove", true}}));
}

// A batch of every kind of member, the removal of an object added in it included.
TEST_F(EditOps, BatchAppliesItsMembersInOrderAndItsInverseRestoresAll) {
  const applied_edit a = ok(R"({"op":"batch","ops":[
      {"op":"add_model","asset":"cube.obj"},
      {"op":"update_model","id":"m1","position":[1,2,3]},
      {"op":"remove_model","id":"m2"},
      {"op":"update_model","id":"m3","scale":2},
      {"op":"add_light","position":[0,1,0]},
      {"op":"remove_light","id":"l1"},
      {"op":"set_sun","power":0.5},
      {"op":"set_ambient","ambient":0.5},
      {"op":"update_sprite","id":"s1","speed":3}]})");
  const json::array& ops = a.op.at("ops").as_array();
  ASSERT_EQ(ops.size(), 9u);
  EXPECT_EQ(ops[0].at("id"), "m3");  // members as applied: ids and every field
  EXPECT_EQ(ops[3].at("scale"), (json::array{2, 2, 2}));
  ASSERT_EQ(a.level.models.size(), 2u);
  EXPECT_EQ(a.level.models[0].position, (vec3{1, 2, 3}));
  EXPECT_EQ(a.level.models[1].id, "m3");
  EXPECT_EQ(a.changes.size(), 9u);
  EXPECT_EQ(a.changes[2].target, "m2");
  EXPECT_EQ(a.changes[2].verb, "removed");
  EXPECT_FALSE(a.updates_only);

  edit_result back = apply_edit(a.level, a.inverse, ids_, ctx_, true);
  ASSERT_TRUE(std::holds_alternative<applied_edit>(back)) << std::get<edit_failure>(back).message;
  EXPECT_EQ(std::get<applied_edit>(back).level, level_);
  edit_result again = apply_edit(level_, std::get<applied_edit>(back).inverse, ids_, ctx_, true);
  ASSERT_TRUE(std::holds_alternative<applied_edit>(again));
  EXPECT_EQ(std::get<applied_edit>(again).level, a.level);
  // The applied op, replayed as a journal replays it, gives the same document.
  id_counters fresh;
  fresh.observe(level_);
  edit_result replayed = apply_edit(level_, a.op, fresh, ctx_, true);
  ASSERT_TRUE(std::holds_alternative<applied_edit>(replayed));
  EXPECT_EQ(std::get<applied_edit>(replayed).level, a.level);
}

TEST_F(EditOps, BatchOfUpdatesOnlyMayJoinAnUndoStep) {
  EXPECT_TRUE(ok(R"({"op":"batch","ops":[{"op":"update_model","id":"m1","position":[1,0,0]},
                                          {"op":"update_light","id":"l1","power":1}]})")
                  .updates_only);
}

TEST_F(EditOps, BatchWithOneBadMemberChangesNothingAndNamesIt) {
  const level_doc before = level_;
  const edit_failure f = refused(json::parse(R"({"op":"batch","ops":[
      {"op":"add_model","asset":"cube.obj"},
      {"op":"update_model","id":"m1","position":[1,0,0]},
      {"op":"update_model","id":"m2","position":[1,"x",0]}]})")
                                     .as_object());
  EXPECT_EQ(f.code, edit_error::invalid_argument);
  EXPECT_EQ(f.message, "ops[2] (update_model m2): position[1]: expected a number");
  EXPECT_EQ(level_, before);
  // The add's id was not used up.
  EXPECT_EQ(ok(R"({"op":"add_model","asset":"cube.obj"})").op.at("id"), "m3");

  const edit_failure missing = refused(
      json::parse(R"({"op":"batch","ops":[{"op":"remove_model","id":"m1"},{"op":"update_model","id":"m1"}]})")
          .as_object());
  EXPECT_EQ(missing.code, edit_error::not_found);
  EXPECT_TRUE(missing.message.starts_with("ops[1] (update_model m1): id: no model")) << missing.message;
}

TEST_F(EditOps, BatchRefusesWhatCannotBeInOne) {
  struct bad_batch {
    std::string op, message;
  };
  json::array too_many;
  for (std::size_t i = 0; i <= max_batch_ops; ++i)
    too_many.push_back(json::object{{"op", "update_model"}, {"id", "m1"}});
  const bad_batch cases[] = {
      {R"({"op":"batch"})", "ops: required"},
      {R"({"op":"batch","ops":{}})", "ops: expected an array of ops"},
      {R"({"op":"batch","ops":[]})", "ops: an empty batch changes nothing"},
      {R"({"op":"batch","ops":[3]})", "ops[0]: expected an object"},
      {R"({"op":"batch","ops":[{"id":"m1"}]})", "ops[0]: op: required"},
      {R"({"op":"batch","ops":[{"op":"batch","ops":[]}]})",
       "ops[0] (batch): op: \"batch\" cannot be in a batch"},
      {R"({"op":"batch","ops":[{"op":"undo"}]})", "ops[0] (undo): op: \"undo\" cannot be in a batch"},
      {R"({"op":"batch","ops":[{"op":"redo"}]})", "ops[0] (redo): op: \"redo\" cannot be in a batch"},
      {R"({"op":"batch","ops":[{"op":"save_level"}]})",
       "ops[0] (save_level): op: \"save_level\" cannot be in a batch"},
      {R"({"op":"batch","ops":[{"op":"load_level"}]})",
       "ops[0] (load_level): op: \"load_level\" cannot be in a batch"},
      {json::serialize(json::object{{"op", "batch"}, {"ops", too_many}}),
       "ops: a batch holds at most 1000 ops, not 1001"},
  };
  for (const bad_batch& c : cases) {
    SCOPED_TRACE(c.op);
    const edit_failure f = refused(json::parse(c.op).as_object());
    EXPECT_EQ(f.code, edit_error::invalid_argument);
    EXPECT_EQ(f.message, c.message);
  }
}

// Only the batch an undo makes may put objects back under their old ids.
TEST_F(EditOps, BatchMembersAreTrustedOnlyWhenTheBatchIs) {
  const char* op = R"({"op":"batch","ops":[{"op":"add_light","id":"l7","position":[0,1,0]}]})";
  EXPECT_EQ(ok(op).level.lights.back().id, "l2");
  edit_result r = apply(op, true);
  ASSERT_TRUE(std::holds_alternative<applied_edit>(r));
  EXPECT_EQ(std::get<applied_edit>(r).level.lights.back().id, "l7");
}

}  // namespace
}  // namespace roomcast::level
