#include "level/level_writer.hpp"

#include <gtest/gtest.h>

#include <boost/json.hpp>

#include "level/level_reader.hpp"

namespace roomcast::level {
namespace {

namespace json = boost::json;

level_doc sample_level() {
  level_doc level;
  model_doc m;
  m.id = "m4";
  m.asset = "a/b.obj";
  m.position = {1.5, 0, -2};
  m.scale = {2, 2, 2};
  m.color = {10, 20, 30};
  m.pivot = "center";
  level.models = {m};
  sprite_doc s;
  s.id = "s2";
  s.texture = "t.png";
  s.position = {0, 0.25, 0};
  s.target = vec3{3, 0, 0};
  s.speed = 1.25;
  level.sprites = {s};
  light_doc l;
  l.id = "l9";
  l.position = {0, 3, 0};
  l.power = 40;
  level.lights = {l};
  level.sun = sun_doc{{0.5, -1, 0}, 2.5, {255, 250, 240}};
  level.ambient = 0.125;
  return level;
}

TEST(LevelWriter, EachObjectIsWrittenAsInTheSceneObject) {
  const level_doc level = sample_level();
  const json::object scene = scene_to_json(level);
  EXPECT_EQ(json::value(model_to_json(level.models[0])), scene.at("models").as_array().at(0));
  EXPECT_EQ(json::value(sprite_to_json(level.sprites[0])), scene.at("sprites").as_array().at(0));
  EXPECT_EQ(json::value(light_to_json(level.lights[0])), scene.at("lights").as_array().at(0));
  EXPECT_EQ(json::value(sun_to_json(*level.sun)), scene.at("sun"));
  EXPECT_EQ(ambient_to_json(level.ambient), scene.at("ambient"));
}

TEST(LevelWriter, ObjectsHaveEveryFieldInOrderAndNoIdWhenTheyHaveNone) {
  const level_doc level = sample_level();
  const json::object model = model_to_json(level.models[0]);
  std::vector<std::string> keys;
  for (const auto& e : model) keys.emplace_back(e.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"id", "asset", "position", "rotation", "scale", "color", "pivot",
                                            "backface_cull", "collide"}));
  EXPECT_EQ(model.at("color"), "#0a141e");
  model_doc unnamed = level.models[0];
  unnamed.id.clear();
  EXPECT_FALSE(model_to_json(unnamed).contains("id"));
  EXPECT_TRUE(light_to_json(light_doc{}).contains("position"));
  EXPECT_FALSE(light_to_json(light_doc{}).contains("id"));
  EXPECT_TRUE(sprite_to_json(sprite_doc{}).at("target").is_null());
}

// Levels from before shadows write back as they were: the fields appear
// only when they differ from their defaults.
TEST(LevelWriter, ShadowFieldsAreWrittenOnlyWhenNotTheirDefaults) {
  level_doc level = sample_level();
  EXPECT_FALSE(scene_to_json(level).contains("shadows"));
  EXPECT_FALSE(model_to_json(level.models[0]).contains("cast_shadows"));
  EXPECT_EQ(serialize_level(level).find("shadows"), std::string::npos);
  level.shadows = true;
  level.models[0].cast_shadows = false;
  EXPECT_EQ(scene_to_json(level).at("shadows"), true);
  EXPECT_EQ(model_to_json(level.models[0]).at("cast_shadows"), false);
  auto back = parse_level(serialize_level(level), "round.json");
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_TRUE(back->level.shadows);
  EXPECT_FALSE(back->level.models[0].cast_shadows);
  EXPECT_EQ(serialize_level(back->level), serialize_level(level));
}

// A group and frozen are written only when set, after the id (and name),
// on models, sprites and lights alike; they read back as written, and a
// broken one names its field.
TEST(LevelWriter, GroupAndFrozenAreWrittenOnlyWhenSetAndReadBack) {
  level_doc level = sample_level();
  EXPECT_EQ(serialize_level(level).find("group"), std::string::npos);
  EXPECT_EQ(serialize_level(level).find("frozen"), std::string::npos);
  level.models[0].group = "Table";
  level.models[0].frozen = true;
  level.sprites[0].group = "Table";
  level.lights[0].frozen = true;
  const json::object model = model_to_json(level.models[0]);
  std::vector<std::string> keys;
  for (const auto& e : model) keys.emplace_back(e.key());
  EXPECT_EQ(std::vector<std::string>(keys.begin(), keys.begin() + 3),
            (std::vector<std::string>{"id", "group", "frozen"}));
  EXPECT_FALSE(sprite_to_json(level.sprites[0]).contains("frozen"));
  EXPECT_FALSE(light_to_json(level.lights[0]).contains("group"));
  auto back = parse_level(serialize_level(level), "groups.json");
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_TRUE(back->warnings.empty());
  EXPECT_EQ(back->level, level);
  EXPECT_EQ(back->level.models[0].group, "Table");
  EXPECT_TRUE(back->level.lights[0].frozen);

  auto bad = parse_level(R"({"models":[{"asset":"a.obj","frozen":"yes"}]})", "f.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "f.json: models[0].frozen: expected true or false");
  bad = parse_level(R"({"lights":[{"position":[0,0,0],"group":7}]})", "f.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "f.json: lights[0].group: expected a string");
  bad = parse_level(
      R"({"sprites":[{"texture":"t.png","position":[0,0,0],"group":")" + std::string(65, 'g') + R"("}]})",
      "f.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "f.json: sprites[0].group: at most 64 bytes");
}

TEST(LevelWriter, IntegralNumbersAreIntegers) {
  EXPECT_TRUE(ambient_to_json(1.0).is_int64());
  EXPECT_TRUE(ambient_to_json(0.5).is_double());
  const json::object light = light_to_json(sample_level().lights[0]);
  EXPECT_TRUE(light.at("power").is_int64());
  EXPECT_EQ(light.at("position"), (json::array{0, 3, 0}));
}

}  // namespace
}  // namespace roomcast::level
