#include "level/level.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <boost/json.hpp>

#include "level/level_files.hpp"
#include "level/level_reader.hpp"
#include "level/level_writer.hpp"
#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;

// docs/protocol.md "Scene object (welcome, level files)".
constexpr const char* protocol_example =
    R"({"models":[{"id":"m1","asset":"assets/room.obj","position":[0,0,0],"rotation":[0,0,0],
            "scale":[1,1,1],"color":"#c8c8c8","pivot":"origin","backface_cull":false}],
 "sprites":[{"id":"s1","texture":"assets/ghost.png","position":[2,0,-3],"size":[1,1.6],
             "target":[2,0,3],"speed":1.0,"loop":true,"billboard":true,"yaw":0}],
 "lights":[{"id":"l1","position":[0,2.5,0],"power":6.0,"color":"#ffffff"}],
 "sun":{"direction":[-0.3,-1,-0.2],"power":0.5,"color":"#ffffff"},
 "ambient":0.15,
 "spawn":{"position":[0,1.7,4],"yaw":0,"pitch":0},
 "fov":60,"background":"#202428"})";

constexpr rgb white{255, 255, 255};

// The error parse_level gives for `text`, or a marker that there was none.
std::string error_of(const std::string& text) {
  auto r = parse_level(text, "default.json");
  return r ? std::string("<parsed without error>") : r.message();
}

level_doc parse_ok(const std::string& text) {
  auto r = parse_level(text, "default.json");
  EXPECT_TRUE(r.ok()) << r.message();
  return r ? r->level : level_doc{};
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A document using every field, with values that are awkward to print.
level_doc rich_level() {
  level_doc l;
  l.name = "Ann's \"room\" \xc3\xbc";
  model_doc a;
  a.id = "m1";
  a.asset = "assets/room.obj";
  a.position = {0.1, -123456.789, 1.0 / 3.0};
  a.rotation = {0, 90, -45.5};
  a.scale = {2, 0.5, -1};
  a.color = {0x12, 0xab, 0xff};
  a.pivot = "origin";
  a.backface_cull = true;
  model_doc b;
  b.id = "m7";
  b.asset = "sub dir/bunny.obj";
  b.position = {19.398150076821906, 60.647264433458076, 1e-7};
  b.pivot = "center";
  b.texture = "sub dir/fur.jpg";
  l.models = {a, b};
  sprite_doc s;
  s.id = "s1";
  s.texture = "assets/ghost.png";
  s.position = {2, 0, -3};
  s.size = {1, 1.6};
  s.target = vec3{2, 0, 3};
  s.speed = 1.25;
  s.loop = true;
  s.billboard = false;
  s.yaw = 33.3;
  sprite_doc t;
  t.id = "s2";
  t.texture = "t.png";
  t.position = {1e6, -1e6, 5e-324};
  l.sprites = {s, t};
  light_doc light;
  light.id = "l1";
  light.position = {0, 2.5, 0};
  light.power = 6;
  light.color = {1, 2, 3};
  l.lights = {light};
  l.sun = sun_doc{{-0.3, -1, -0.2}, 0.5, {255, 250, 240}};
  l.ambient = 0.15;
  l.spawn = {{0, 1.7, 4}, -170.25, 12.5};
  l.fov = 75;
  l.background = {0, 0, 0};
  return l;
}

// ---------------------------------------------------------------------------
// Colours
// ---------------------------------------------------------------------------

TEST(HexColor, PrintsLowercaseAndReadsEitherCase) {
  EXPECT_EQ(to_hex({0xab, 0x01, 0xff}), "#ab01ff");
  EXPECT_EQ(to_hex({}), "#000000");
  EXPECT_EQ(parse_hex_color("#AB01ff"), (rgb{0xab, 0x01, 0xff}));
  EXPECT_EQ(parse_hex_color("#202428"), (rgb{0x20, 0x24, 0x28}));
}

TEST(HexColor, RefusesAnythingButSevenCharacters) {
  for (const char* bad : {"", "#", "#abc", "ab01ff", "#ab01f", "#ab01ff0", "#ab01fg", "#+1+1+1", "#-1ffff",
                          "# 1 1 1", "0xab01ff"}) {
    EXPECT_FALSE(parse_hex_color(bad).has_value()) << bad;
  }
}

// ---------------------------------------------------------------------------
// Parsing
// ---------------------------------------------------------------------------

TEST(LevelParse, ProtocolExampleHasTheListedValues) {
  auto r = parse_level(protocol_example, "example.json");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r->warnings.empty());
  const level_doc& l = r->level;
  ASSERT_EQ(l.models.size(), 1u);
  const model_doc& m = l.models[0];
  EXPECT_EQ(m.id, "m1");
  EXPECT_EQ(m.asset, "assets/room.obj");
  EXPECT_EQ(m.position, (vec3{0, 0, 0}));
  EXPECT_EQ(m.rotation, (vec3{0, 0, 0}));
  EXPECT_EQ(m.scale, (vec3{1, 1, 1}));
  EXPECT_EQ(m.color, (rgb{0xc8, 0xc8, 0xc8}));
  EXPECT_EQ(m.pivot, "origin");
  EXPECT_FALSE(m.backface_cull);
  EXPECT_TRUE(m.collide);       // the default
  EXPECT_TRUE(m.cast_shadows);  // the default
  EXPECT_FALSE(l.shadows);      // the default
  ASSERT_EQ(l.sprites.size(), 1u);
  const sprite_doc& s = l.sprites[0];
  EXPECT_EQ(s.id, "s1");
  EXPECT_EQ(s.texture, "assets/ghost.png");
  EXPECT_EQ(s.position, (vec3{2, 0, -3}));
  EXPECT_EQ(s.size, (std::array<double, 2>{1, 1.6}));
  EXPECT_EQ(s.target, (vec3{2, 0, 3}));
  EXPECT_EQ(s.speed, 1.0);
  EXPECT_TRUE(s.loop);
  EXPECT_TRUE(s.billboard);
  EXPECT_EQ(s.yaw, 0);
  ASSERT_EQ(l.lights.size(), 1u);
  EXPECT_EQ(l.lights[0].id, "l1");
  EXPECT_EQ(l.lights[0].position, (vec3{0, 2.5, 0}));
  EXPECT_EQ(l.lights[0].power, 6.0);
  EXPECT_EQ(l.lights[0].color, white);
  ASSERT_TRUE(l.sun.has_value());
  EXPECT_EQ(l.sun->direction, (vec3{-0.3, -1, -0.2}));
  EXPECT_EQ(l.sun->power, 0.5);
  EXPECT_EQ(l.sun->color, white);
  EXPECT_EQ(l.ambient, 0.15);
  EXPECT_EQ(l.spawn, (camera_doc{{0, 1.7, 4}, 0, 0}));
  EXPECT_EQ(l.fov, 60);
  EXPECT_EQ(l.background, (rgb{0x20, 0x24, 0x28}));
  EXPECT_EQ(l.name, "");
}

TEST(LevelParse, AbsentFieldsTakeTheDefaults) {
  EXPECT_EQ(parse_ok("{}"), level_doc{});
  const level_doc l = parse_ok(R"({"models":[{"asset":"a.obj"}],
    "sprites":[{"texture":"t.png","position":[1,2,3]}],
    "lights":[{"position":[0,1,0]}], "sun":{}})");
  ASSERT_EQ(l.models.size(), 1u);
  const model_doc& m = l.models[0];
  EXPECT_EQ(m.position, (vec3{0, 0, 0}));
  EXPECT_EQ(m.rotation, (vec3{0, 0, 0}));
  EXPECT_EQ(m.scale, (vec3{1, 1, 1}));
  EXPECT_EQ(m.color, (rgb{0xc8, 0xc8, 0xc8}));
  EXPECT_EQ(m.pivot, "base");
  EXPECT_FALSE(m.backface_cull);
  ASSERT_EQ(l.sprites.size(), 1u);
  const sprite_doc& s = l.sprites[0];
  EXPECT_EQ(s.size, (std::array<double, 2>{1, 1}));
  EXPECT_FALSE(s.target.has_value());
  EXPECT_EQ(s.speed, 1.0);
  EXPECT_FALSE(s.loop);
  EXPECT_TRUE(s.billboard);
  EXPECT_EQ(s.yaw, 0);
  ASSERT_EQ(l.lights.size(), 1u);
  EXPECT_EQ(l.lights[0].power, 5);
  EXPECT_EQ(l.lights[0].color, white);
  ASSERT_TRUE(l.sun.has_value());
  EXPECT_EQ(l.sun->direction, (vec3{0, -1, 0}));
  EXPECT_EQ(l.sun->power, 0);
  EXPECT_EQ(l.sun->color, white);
  EXPECT_EQ(l.ambient, 0);
  EXPECT_EQ(l.spawn, (camera_doc{{0, 1.7, 4}, 0, 0}));
  EXPECT_EQ(l.fov, 60);
  EXPECT_EQ(l.background, (rgb{0x20, 0x24, 0x28}));
  EXPECT_FALSE(parse_ok(R"({"ambient":0.5})").sun.has_value());
}

TEST(LevelParse, NullFieldsCountAsAbsent) {
  const level_doc l = parse_ok(R"({"sun":null,"fov":null,"models":[{"asset":"a.obj","color":null}]})");
  EXPECT_FALSE(l.sun.has_value());
  EXPECT_EQ(l.fov, 60);
  EXPECT_EQ(l.models.at(0).color, (rgb{200, 200, 200}));
}

TEST(LevelParse, ReadsTheLevelFileHeader) {
  const level_doc l = parse_ok(R"({"format":"roomcast-level","version":1,"name":"Lobby","models":[]})");
  EXPECT_EQ(l.name, "Lobby");
  EXPECT_EQ(parse_ok(R"({"format":"roomcast-level","version":1.0})").name, "");
}

TEST(LevelParse, RefusesAnotherFormatOrVersion) {
  EXPECT_EQ(error_of(R"({"format":"gltf","version":1})"),
            "default.json: format: expected \"roomcast-level\"");
  EXPECT_EQ(error_of(R"({"format":7,"version":1})"), "default.json: format: expected \"roomcast-level\"");
  EXPECT_EQ(error_of(R"({"format":"roomcast-level","version":2})"),
            "default.json: version: unsupported; this server reads version 1");
  EXPECT_EQ(error_of(R"({"format":"roomcast-level","version":"1"})"),
            "default.json: version: unsupported; this server reads version 1");
  EXPECT_EQ(error_of(R"({"version":2})"), "default.json: version: unsupported; this server reads version 1");
  EXPECT_EQ(error_of(R"({"format":"roomcast-level"})"), "default.json: version: missing; expected 1");
  EXPECT_EQ(error_of(R"({"format":"roomcast-level","version":1,"name":3})"),
            "default.json: name: expected a string");
}

TEST(LevelParse, ScaleMayBeOneNumber) {
  EXPECT_EQ(parse_ok(R"({"models":[{"asset":"a.obj","scale":2.5}]})").models.at(0).scale,
            (vec3{2.5, 2.5, 2.5}));
  EXPECT_EQ(parse_ok(R"({"models":[{"asset":"a.obj","scale":[1,-2,3]}]})").models.at(0).scale,
            (vec3{1, -2, 3}));
}

TEST(LevelParse, SpriteTargetMayBeNullOrAbsent) {
  const level_doc l = parse_ok(R"({"sprites":[{"texture":"t.png","position":[0,0,0],"target":null},
    {"texture":"t.png","position":[0,0,0]}, {"texture":"t.png","position":[0,0,0],"target":[1,2,3]}]})");
  ASSERT_EQ(l.sprites.size(), 3u);
  EXPECT_FALSE(l.sprites[0].target.has_value());
  EXPECT_FALSE(l.sprites[1].target.has_value());
  EXPECT_EQ(l.sprites[2].target, (vec3{1, 2, 3}));
}

TEST(LevelParse, NamesTheBadField) {
  struct bad_case {
    std::string json;
    std::string error;
  };
  const std::string m = R"({"models":[{"asset":"a.obj",)";
  const std::string s = R"({"sprites":[{"texture":"t.png","position":[0,0,0],)";
  const std::string l = R"({"lights":[{"position":[0,0,0],)";
  const std::vector<bad_case> cases = {
      {R"({"models":[{"asset":"a.obj"},{"asset":"b.obj"},{"asset":"c.obj","scale":"big"}]})",
       "models[2].scale: expected a number or [x,y,z]"},
      {m + R"("scale":[1,2]}]})", "models[0].scale: expected a number or [x,y,z]"},
      {m + R"("scale":0}]})", "models[0].scale: must be a non-zero finite number within -1e4..1e4"},
      {m + R"("scale":[1,0,1]}]})", "models[0].scale[1]: must be a non-zero finite number within -1e4..1e4"},
      {m + R"("scale":20000}]})", "models[0].scale: must be a non-zero finite number within -1e4..1e4"},
      {m + R"("scale":[1,1,-10001]}]})",
       "models[0].scale[2]: must be a non-zero finite number within -1e4..1e4"},
      {m + R"("position":[0,"x",0]}]})", "models[0].position[1]: expected a number"},
      {m + R"("position":[0,0]}]})", "models[0].position: expected [x,y,z]"},
      {m + R"("position":{"x":0}}]})", "models[0].position: expected [x,y,z]"},
      {m + R"("position":[2e6,0,0]}]})", "models[0].position[0]: must be a finite number within -1e6..1e6"},
      {m + R"("rotation":"0"}]})", "models[0].rotation: expected [x,y,z]"},
      {m + R"("rotation":[0,0,1e7]}]})", "models[0].rotation[2]: must be a finite number within -1e6..1e6"},
      {m + R"("color":"red"}]})", "models[0].color: expected \"#rrggbb\""},
      {m + R"("color":"#12345"}]})", "models[0].color: expected \"#rrggbb\""},
      {m + R"("color":255}]})", "models[0].color: expected \"#rrggbb\""},
      {m + R"("pivot":"top"}]})", "models[0].pivot: expected \"base\", \"center\" or \"origin\""},
      {m + R"("pivot":1}]})", "models[0].pivot: expected \"base\", \"center\" or \"origin\""},
      {m + R"("texture":7}]})", "models[0].texture: expected a path to a .png, .jpg or .jpeg image"},
      {m + R"("texture":""}]})", "models[0].texture: expected a path to a .png, .jpg or .jpeg image"},
      {m + R"("texture":"b.obj"}]})", "models[0].texture: expected a path to a .png, .jpg or .jpeg image"},
      {m + R"("backface_cull":1}]})", "models[0].backface_cull: expected true or false"},
      {m + R"("collide":"no"}]})", "models[0].collide: expected true or false"},
      {m + R"("cast_shadows":1}]})", "models[0].cast_shadows: expected true or false"},
      {m + R"("id":5}]})", "models[0].id: expected a non-empty string"},
      {m + R"("id":""}]})", "models[0].id: expected a non-empty string"},
      {R"({"models":[{"position":[0,0,0]}]})", "models[0].asset: missing; expected a non-empty path string"},
      {R"({"models":[{"asset":""}]})", "models[0].asset: expected a non-empty path string"},
      {R"({"models":[{"asset":5}]})", "models[0].asset: expected a non-empty path string"},
      {R"({"models":{}})", "models: expected an array"},
      {R"({"models":[5]})", "models[0]: expected an object"},
      {l + R"("power":-1}]})", "lights[0].power: must be a finite number >= 0 and <= 1e13"},
      {l + R"("power":2e13}]})", "lights[0].power: must be a finite number >= 0 and <= 1e13"},
      {l + R"("power":"bright"}]})", "lights[0].power: expected a number"},
      {l + R"("color":"#fff"}]})", "lights[0].color: expected \"#rrggbb\""},
      {R"({"lights":[{"power":1}]})", "lights[0].position: missing; expected [x,y,z]"},
      {R"({"sun":{"direction":[0,0,0]}})", "sun.direction: must not be [0,0,0]"},
      {R"({"sun":{"power":-0.5}})", "sun.power: must be a finite number >= 0 and <= 1e13"},
      {R"({"sun":{"color":"white"}})", "sun.color: expected \"#rrggbb\""},
      {R"({"sun":"yes"})", "sun: expected an object"},
      {R"({"ambient":1.5})", "ambient: must be in 0..1"},
      {R"({"shadows":"on"})", "shadows: expected true or false"},
      {R"({"ambient":-0.1})", "ambient: must be in 0..1"},
      {R"({"ambient":"dim"})", "ambient: expected a number"},
      {R"({"fov":10})", "fov: must be in 20..120"},
      {R"({"fov":130})", "fov: must be in 20..120"},
      {R"({"spawn":{"pitch":90}})", "spawn.pitch: must be in -89..89"},
      {R"({"spawn":{"pitch":-89.5}})", "spawn.pitch: must be in -89..89"},
      {R"({"spawn":{"yaw":"x"}})", "spawn.yaw: expected a number"},
      {R"({"spawn":{"position":[0,1e7,0]}})", "spawn.position[1]: must be a finite number within -1e6..1e6"},
      {R"({"spawn":[0,1,2]})", "spawn: expected an object"},
      {R"({"background":"#2024"})", "background: expected \"#rrggbb\""},
      {R"({"sprites":[{"position":[0,0,0]}]})",
       "sprites[0].texture: missing; expected a non-empty path string"},
      {R"({"sprites":[{"texture":"t.png"}]})", "sprites[0].position: missing; expected [x,y,z]"},
      {s + R"("size":[0,1]}]})", "sprites[0].size[0]: must be > 0 and <= 1e4"},
      {s + R"("size":[1,20000]}]})", "sprites[0].size[1]: must be > 0 and <= 1e4"},
      {s + R"("size":[1]}]})", "sprites[0].size: expected [w,h]"},
      {s + R"("speed":-1}]})", "sprites[0].speed: must be in 0..1000"},
      {s + R"("speed":1001}]})", "sprites[0].speed: must be in 0..1000"},
      {s + R"("target":[0,0]}]})", "sprites[0].target: expected [x,y,z]"},
      {s + R"("loop":"yes"}]})", "sprites[0].loop: expected true or false"},
      {s + R"("billboard":0}]})", "sprites[0].billboard: expected true or false"},
      {s + R"("yaw":1e7}]})", "sprites[0].yaw: must be a finite number within -1e6..1e6"},
      {"[1,2,3]", "expected a JSON object (a level file or a scene object)"},
  };
  for (const bad_case& c : cases) {
    EXPECT_EQ(error_of(c.json), "default.json: " + c.error) << c.json;
  }
}

TEST(LevelParse, HugeNumbersAreInfinityAndRefused) {
  // Boost.JSON reads 1e999 as infinity; it must not get into a level.
  EXPECT_EQ(error_of(R"({"ambient":1e999})"), "default.json: ambient: must be in 0..1");
  EXPECT_EQ(error_of(R"({"lights":[{"position":[0,0,0],"power":1e999}]})"),
            "default.json: lights[0].power: must be a finite number >= 0 and <= 1e13");
  EXPECT_EQ(error_of(R"({"models":[{"asset":"a.obj","position":[-1e999,0,0]}]})"),
            "default.json: models[0].position[0]: must be a finite number within -1e6..1e6");
  EXPECT_EQ(error_of(R"({"models":[{"asset":"a.obj","scale":1e999}]})"),
            "default.json: models[0].scale: must be a non-zero finite number within -1e4..1e4");
  EXPECT_EQ(error_of(R"({"sprites":[{"texture":"t","position":[0,0,0],"speed":1e999}]})"),
            "default.json: sprites[0].speed: must be in 0..1000");
  EXPECT_EQ(error_of(R"({"fov":-1e999})"), "default.json: fov: must be in 20..120");
}

TEST(LevelParse, ReadsDoublesExactly) {
  // Boost.JSON 1.81 alone reads these one ulp off.
  const level_doc l =
      parse_ok(R"({"spawn":{"position":[19.398150076821906,60.647264433458076,1.3927926388013963e-143]}})");
  EXPECT_EQ(l.spawn.position, (vec3{19.398150076821906, 60.647264433458076, 1.3927926388013963e-143}));
  EXPECT_EQ(parse_ok(R"({"ambient":1e-999})").ambient, 0.0);
}

TEST(LevelParse, UnknownFieldsAreWarningsWithTheirPath) {
  auto r = parse_level(R"({"colour":"#ffffff","models":[{"asset":"a.obj"},{"asset":"b.obj","colour":"#fff"}],
    "sprites":[{"texture":"t.png","position":[0,0,0],"speeed":2}], "lights":[{"position":[0,1,0],"radius":3}],
    "sun":{"dir":[0,-1,0]}, "spawn":{"fov":90}})",
                       "default.json");
  ASSERT_TRUE(r.ok()) << r.message();
  const std::vector<std::string> expected = {
      "default.json: colour: unknown field, ignored",
      "default.json: models[1].colour: unknown field, ignored",
      "default.json: sprites[0].speeed: unknown field, ignored",
      "default.json: lights[0].radius: unknown field, ignored",
      "default.json: sun.dir: unknown field, ignored",
      "default.json: spawn.fov: unknown field, ignored",
  };
  EXPECT_EQ(r->warnings, expected);
  EXPECT_EQ(r->level.models.at(1).color, (rgb{200, 200, 200}));
}

TEST(LevelParse, ListsAtMostAHundredUnknownFields) {
  std::string text = "{";
  for (int i = 0; i < 150; ++i) text += "\"x" + std::to_string(i) + "\":0,";
  text += "\"fov\":60}";
  auto r = parse_level(text, "a.json");
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->warnings.size(), 101u);
  EXPECT_EQ(r->warnings.front(), "a.json: x0: unknown field, ignored");
  EXPECT_EQ(r->warnings.back(), "a.json: 50 more unknown fields, ignored");
}

TEST(LevelParse, InvalidJsonNamesTheLine) {
  EXPECT_EQ(error_of("{\n  \"models\": [\n    {\"asset\": \"a.obj\",}\n  ]\n}")
                .rfind("default.json:3: invalid JSON", 0),
            0u)
      << error_of("{\n  \"models\": [\n    {\"asset\": \"a.obj\",}\n  ]\n}");
  EXPECT_EQ(error_of("{\n\"fov\": 60,\n\n\"ambient\": x}").rfind("default.json:4: invalid JSON", 0), 0u);
  EXPECT_EQ(error_of("{\n\"fov\":").rfind("default.json:2: invalid JSON", 0), 0u);
  EXPECT_EQ(error_of("{} {}").rfind("default.json:1: invalid JSON", 0), 0u);
  EXPECT_EQ(error_of("").rfind("default.json:1: invalid JSON", 0), 0u);
  auto r = parse_level("\n\n[", "");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind("line 3: invalid JSON", 0), 0u) << r.message();
}

TEST(LevelParse, MessagesLeaveOutAnEmptyFileName) {
  auto r = parse_level(R"({"ambient":2})", "");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "ambient: must be in 0..1");
}

TEST(LevelParse, AssignsMissingIdsSkippingThoseInUse) {
  const level_doc l = parse_ok(R"({"models":[{"id":"m2","asset":"a"},{"asset":"b"},{"asset":"c"}],
    "sprites":[{"texture":"t","position":[0,0,0]}],
    "lights":[{"position":[0,0,0]},{"id":"l1","position":[0,0,0]},{"id":"m3","position":[0,0,0]}]})");
  ASSERT_EQ(l.models.size(), 3u);
  EXPECT_EQ(l.models[0].id, "m2");
  EXPECT_EQ(l.models[1].id, "m1");
  EXPECT_EQ(l.models[2].id, "m4");  // m3 is a light's
  EXPECT_EQ(l.sprites.at(0).id, "s1");
  ASSERT_EQ(l.lights.size(), 3u);
  EXPECT_EQ(l.lights[0].id, "l2");
  EXPECT_EQ(l.lights[1].id, "l1");
  EXPECT_EQ(l.lights[2].id, "m3");
}

TEST(LevelParse, RefusesDuplicateIds) {
  EXPECT_EQ(error_of(R"({"models":[{"id":"a","asset":"x"},{"id":"a","asset":"y"}]})"),
            "default.json: models[1].id: duplicate id \"a\"");
  EXPECT_EQ(error_of(R"({"models":[{"id":"x","asset":"x"}],"lights":[{"id":"x","position":[0,0,0]}]})"),
            "default.json: lights[0].id: duplicate id \"x\"");
}

TEST(LevelParse, RefusesMoreThanTheLimits) {
  auto many = [](const char* key, const char* element, std::size_t n) {
    std::string text = std::string("{\"") + key + "\":[";
    for (std::size_t i = 0; i < n; ++i) text += (i ? "," : "") + std::string(element);
    return text + "]}";
  };
  EXPECT_EQ(error_of(many("lights", R"({"position":[0,0,0]})", 1025)),
            "default.json: lights: a level holds at most 1024 lights, this one has 1025");
  EXPECT_EQ(parse_ok(many("lights", R"({"position":[0,0,0]})", 1024)).lights.size(), 1024u);
  EXPECT_EQ(error_of(many("sprites", R"({"texture":"t","position":[0,0,0]})", 10001)),
            "default.json: sprites: a level holds at most 10000 sprites, this one has 10001");
  EXPECT_EQ(error_of(many("models", R"({"asset":"a"})", 100001)),
            "default.json: models: a level holds at most 100000 models, this one has 100001");
}

// ---------------------------------------------------------------------------
// Serializing
// ---------------------------------------------------------------------------

TEST(LevelSerialize, ParsesBackToTheSameDocument) {
  const level_doc l = rich_level();
  const std::string text = serialize_level(l);
  auto r = parse_level(text, "rich.json");
  ASSERT_TRUE(r.ok()) << r.message() << "\n" << text;
  EXPECT_TRUE(r->warnings.empty());
  EXPECT_EQ(r->level, l) << text;
}

TEST(LevelSerialize, RandomDoublesRoundTripExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1, 1);
  std::uniform_int_distribution<int> exponent(-30, 6);
  level_doc l;
  for (int i = 0; i < 2000; ++i) {
    model_doc m;
    m.asset = "a.obj";
    for (double& x : m.position) x = std::clamp(mantissa(rng) * std::pow(10.0, exponent(rng)), -1e6, 1e6);
    for (double& x : m.rotation) x = mantissa(rng) * 360;
    l.models.push_back(m);
  }
  // Without ids the file leaves them out, and reading assigns them.
  const std::string text = serialize_level(l);
  EXPECT_EQ(text.find("\"id\""), std::string::npos);
  auto r = parse_level(text, "");
  ASSERT_TRUE(r.ok()) << r.message();
  for (std::size_t i = 0; i < l.models.size(); ++i) l.models[i].id = "m" + std::to_string(i + 1);
  EXPECT_TRUE(r->level == l);
}

TEST(LevelSerialize, IsByteIdenticalAcrossCallsAndCycles) {
  const level_doc l = rich_level();
  const std::string once = serialize_level(l);
  EXPECT_EQ(serialize_level(l), once);
  auto r = parse_level(once, "");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(serialize_level(r->level), once);

  auto example = parse_level(protocol_example, "");
  ASSERT_TRUE(example.ok());
  const std::string from_example = serialize_level(example->level);
  auto again = parse_level(from_example, "");
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(serialize_level(again->level), from_example);
}

TEST(LevelSerialize, WritesFixedKeyOrderOneObjectPerLine) {
  level_doc l;
  l.name = "tiny";
  l.ambient = 0.25;
  model_doc m;
  m.id = "m1";
  m.asset = "assets/room.obj";
  m.rotation = {0, 90, 0};
  m.pivot = "origin";
  l.models.push_back(m);
  light_doc light;
  light.id = "l1";
  light.position = {0, 2.5, 0};
  light.power = 6;
  l.lights.push_back(light);
  const std::string expected = R"({
  "format": "roomcast-level",
  "version": 1,
  "name": "tiny",
  "fov": 60,
  "background": "#202428",
  "ambient": 0.25,
  "spawn": {"position": [0, 1.7, 4], "yaw": 0, "pitch": 0},
  "lights": [
    {"id": "l1", "position": [0, 2.5, 0], "power": 6, "color": "#ffffff"}
  ],
  "models": [
    {"id": "m1", "asset": "assets/room.obj", "position": [0, 0, 0], "rotation": [0, 90, 0], "scale": [1, 1, 1], "color": "#c8c8c8", "pivot": "origin", "backface_cull": false, "collide": true}
  ],
  "sprites": []
}
)";
  EXPECT_EQ(serialize_level(l), expected);

  l.sun = sun_doc{};
  const std::string with_sun = serialize_level(l);
  EXPECT_NE(with_sun.find("  \"spawn\": {\"position\": [0, 1.7, 4], \"yaw\": 0, \"pitch\": 0},\n"
                          "  \"sun\": {\"direction\": [0, -1, 0], \"power\": 0, \"color\": \"#ffffff\"},\n"
                          "  \"lights\": [\n"),
            std::string::npos)
      << with_sun;
}

TEST(LevelSerialize, WritesNoNegativeZeroAndNullTargets) {
  level_doc l;
  l.spawn.yaw = -0.0;
  sprite_doc s;
  s.id = "s1";
  s.texture = "t.png";
  l.sprites.push_back(s);
  const std::string text = serialize_level(l);
  EXPECT_NE(text.find("\"yaw\": 0, \"pitch\": 0}"), std::string::npos) << text;
  EXPECT_NE(text.find("\"target\": null"), std::string::npos) << text;
  EXPECT_EQ(text.find("-0"), std::string::npos) << text;
}

TEST(SceneToJson, IsTheProtocolSceneObject) {
  const level_doc l = parse_ok(protocol_example);
  const boost::json::object scene = scene_to_json(l);
  std::vector<std::string> keys;
  for (const auto& e : scene) keys.emplace_back(e.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"models", "sprites", "lights", "sun", "ambient", "spawn", "fov",
                                            "background"}));
  EXPECT_EQ(scene.at("fov"), boost::json::value(60));
  EXPECT_EQ(scene.at("background"), boost::json::value("#202428"));
  EXPECT_EQ(scene.at("models").at(0).at("pivot"), boost::json::value("origin"));
  EXPECT_EQ(scene.at("sprites").at(0).at("size").at(1).as_double(), 1.6);
  // What the server sends parses back to the same level.
  auto r = parse_level(boost::json::serialize(scene), "");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->level, l);

  level_doc no_sun;
  EXPECT_FALSE(scene_to_json(no_sun).contains("sun"));
}

// ---------------------------------------------------------------------------
// Paths
// ---------------------------------------------------------------------------

// A levels folder with a sub folder, and a folder outside it.
struct level_tree {
  test::temp_dir dir;
  fs::path root = dir.path() / "levels";
  fs::path outside = dir.path() / "outside";
  level_tree() {
    fs::create_directories(root / "sub" / "deeper");
    fs::create_directories(root / "assets");
    fs::create_directories(outside);
    dir.write("outside/secret.obj", "v 0 0 0\n");
    dir.write("levels/assets/a.obj", "v 0 0 0\n");
  }
};

std::string refusal(const level_tree& t, const fs::path& base, std::string_view relative) {
  auto r = resolve_under_root(t.root, base, relative);
  return r ? "<accepted " + r->string() + ">" : r.message();
}

TEST(PathConfinement, RefusesClimbingOut) {
  level_tree t;
  EXPECT_EQ(refusal(t, t.root, "../x.obj"), "\"../x.obj\" leaves the levels folder");
  EXPECT_EQ(refusal(t, t.root, "a/../../x"), "\"a/../../x\" leaves the levels folder");
  EXPECT_EQ(refusal(t, t.root / "sub", "../../outside/secret.obj"),
            "\"../../outside/secret.obj\" leaves the levels folder");
  EXPECT_EQ(refusal(t, t.root, ".."), "\"..\" leaves the levels folder");
}

TEST(PathConfinement, RefusesAbsolutePaths) {
  level_tree t;
  EXPECT_EQ(refusal(t, t.root, "/etc/passwd"),
            "\"/etc/passwd\" is an absolute path; paths are relative to the level");
  EXPECT_NE(refusal(t, t.root, (t.root / "assets/a.obj").string()).find("is an absolute path"),
            std::string::npos);
}

TEST(PathConfinement, RefusesASymlinkLeadingOut) {
  level_tree t;
  fs::create_directory_symlink(t.outside, t.root / "link");
  fs::create_symlink(t.outside / "secret.obj", t.root / "sub" / "evil.obj");
  EXPECT_EQ(refusal(t, t.root, "link/secret.obj"), "\"link/secret.obj\" leaves the levels folder");
  EXPECT_EQ(refusal(t, t.root / "sub", "evil.obj"), "\"evil.obj\" leaves the levels folder");
  // A link that stays inside is fine.
  fs::create_directory_symlink(t.root / "assets", t.root / "sub" / "shared");
  auto r = resolve_under_root(t.root, t.root / "sub", "shared/a.obj");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(*r, fs::canonical(t.root / "assets" / "a.obj"));
}

TEST(PathConfinement, RefusesNulEmptyAndOverlong) {
  level_tree t;
  EXPECT_EQ(refusal(t, t.root, std::string("a\0.obj", 6)), "\"a\\u0000.obj\" contains a NUL byte");
  EXPECT_EQ(refusal(t, t.root, ""), "\"\" is an empty path");
  const std::string long_name(256, 'n');
  EXPECT_NE(refusal(t, t.root, "sub/" + long_name).find("has a name longer than 255 bytes"),
            std::string::npos);
  std::string long_path;
  for (int i = 0; i < 20; ++i) long_path += std::string(250, 'p') + "/";
  long_path += "a.obj";
  const std::string message = refusal(t, t.root, long_path);
  EXPECT_NE(message.find("is longer than 4096 bytes"), std::string::npos) << message;
  EXPECT_LT(message.size(), 200u);  // the path is cut short in the message
  // 255 bytes is allowed.
  EXPECT_TRUE(resolve_under_root(t.root, t.root, std::string(255, 'n')).ok());
}

TEST(PathConfinement, AcceptsPathsThatStayInside) {
  level_tree t;
  const fs::path real_root = fs::canonical(t.root);
  auto nested = resolve_under_root(t.root, t.root, "sub/deeper/model.obj");
  ASSERT_TRUE(nested.ok()) << nested.message();
  EXPECT_EQ(*nested, real_root / "sub" / "deeper" / "model.obj");
  auto climbing = resolve_under_root(t.root, t.root / "sub" / "deeper", "../../assets/a.obj");
  ASSERT_TRUE(climbing.ok()) << climbing.message();
  EXPECT_EQ(*climbing, real_root / "assets" / "a.obj");
  auto relative_base = resolve_under_root(t.root, "sub", "./x/../y.png");
  ASSERT_TRUE(relative_base.ok()) << relative_base.message();
  EXPECT_EQ(*relative_base, real_root / "sub" / "y.png");
}

TEST(PathConfinement, WorksWhenTheRootIsReachedThroughASymlink) {
  level_tree t;
  const fs::path alias = t.dir.path() / "alias";
  fs::create_directory_symlink(t.root, alias);
  auto r = resolve_under_root(alias, alias / "sub", "../assets/a.obj");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(*r, fs::canonical(t.root / "assets" / "a.obj"));
}

TEST(PathConfinement, RefusesABaseFolderOutsideTheRoot) {
  level_tree t;
  auto r = resolve_under_root(t.root, t.outside, "secret.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("is outside the levels folder"), std::string::npos) << r.message();
}

// ---------------------------------------------------------------------------
// Level files
// ---------------------------------------------------------------------------

TEST(LevelFile, ReadsAFileAndKeepsPathsAsWritten) {
  level_tree t;
  t.dir.write("levels/sub/room.json",
              R"({"format":"roomcast-level","version":1,"name":"Room",
                  "models":[{"asset":"../assets/a.obj"}],"sprites":[{"texture":"deeper/ghost.png","position":[0,0,0]}],
                  "extra":1})");
  auto r = read_level_file(t.root / "sub" / "room.json", t.root);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->level.name, "Room");
  EXPECT_EQ(r->level.models.at(0).asset, "../assets/a.obj");
  EXPECT_EQ(r->level.sprites.at(0).texture, "deeper/ghost.png");
  EXPECT_EQ(r->warnings, std::vector<std::string>{"sub/room.json: extra: unknown field, ignored"});
  // A relative file name is taken relative to the root.
  auto relative = read_level_file("sub/room.json", t.root);
  ASSERT_TRUE(relative.ok()) << relative.message();
  EXPECT_EQ(relative->level, r->level);
}

TEST(LevelFile, RefusesAnAssetThatClimbsOut) {
  level_tree t;
  t.dir.write("levels/bad.json", R"({"models":[{"asset":"assets/a.obj"},{"asset":"assets/a.obj"},
    {"asset":"assets/a.obj"},{"asset":"../../etc/passwd"}]})");
  auto r = read_level_file(t.root / "bad.json", t.root);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "bad.json: models[3].asset: \"../../etc/passwd\" leaves the levels folder");

  t.dir.write("levels/sub/abs.json", R"({"sprites":[{"texture":"/etc/x.png","position":[0,0,0]}]})");
  auto a = read_level_file(t.root / "sub" / "abs.json", t.root);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.message(),
            "sub/abs.json: sprites[0].texture: \"/etc/x.png\" is an absolute path; paths are relative to the "
            "level");
}

TEST(LevelFile, RefusesAModelTextureThatClimbsOut) {
  level_tree t;
  t.dir.write("levels/bad.json", R"({"models":[{"asset":"assets/a.obj","texture":"../x.png"}]})");
  auto r = read_level_file(t.root / "bad.json", t.root);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "bad.json: models[0].texture: \"../x.png\" leaves the levels folder");
}

TEST(LevelFile, RefusesAFileOutsideTheRoot) {
  level_tree t;
  t.dir.write("outside/level.json", "{}");
  auto r = read_level_file(t.outside / "level.json", t.root);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("is outside the levels folder"), std::string::npos) << r.message();
  EXPECT_FALSE(read_level_file("../outside/level.json", t.root).ok());
  fs::create_symlink(t.outside / "level.json", t.root / "linked.json");
  EXPECT_FALSE(read_level_file(t.root / "linked.json", t.root).ok());
}

TEST(LevelFile, RefusesATooLargeOrMissingFile) {
  level_tree t;
  t.dir.write("levels/big.json", R"({"fov": 60, "ambient": 0.5})");
  auto big = read_level_file(t.root / "big.json", t.root, 10);
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.message(), "big.json: the file is 27 bytes, over the limit of 10 bytes");
  EXPECT_TRUE(read_level_file(t.root / "big.json", t.root).ok());
  auto missing = read_level_file(t.root / "nope.json", t.root);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.message(), "nope.json: no such level file");
  EXPECT_FALSE(read_level_file(t.root / "sub", t.root).ok());
}

TEST(LevelFile, ParseErrorsNameTheFileRelativeToTheRoot) {
  level_tree t;
  t.dir.write("levels/sub/broken.json", "{\n\"fov\": 500\n}");
  auto r = read_level_file(t.root / "sub" / "broken.json", t.root);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "sub/broken.json: fov: must be in 20..120");
}

TEST(LevelFile, WritesAtomicallyKeepingTheLastVersion) {
  level_tree t;
  const fs::path file = t.root / "saved.json";
  level_doc first = rich_level();
  ASSERT_TRUE(write_level_file(file, first).ok());
  EXPECT_EQ(read_all(file), serialize_level(first));
  EXPECT_FALSE(fs::exists(t.root / "saved.json.bak"));

  level_doc second = first;
  second.name = "second";
  second.models.pop_back();
  auto w = write_level_file(file, second);
  ASSERT_TRUE(w.ok()) << w.message();
  EXPECT_EQ(read_all(file), serialize_level(second));
  EXPECT_EQ(read_all(t.root / "saved.json.bak"), serialize_level(first));

  // Stays within the root, so read_level_file takes it back: the same document.
  level_doc third = second;
  third.models.clear();
  for (auto& s : third.sprites) s.texture = "assets/ghost.png";
  ASSERT_TRUE(write_level_file(file, third).ok());
  EXPECT_EQ(read_all(t.root / "saved.json.bak"), serialize_level(second));
  auto back = read_level_file(file, t.root);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->level, third);

  // No temporary file is left behind.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(t.root)) {
    if (e.is_regular_file()) names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"saved.json", "saved.json.bak"}));
}

TEST(LevelFile, WriteIntoAMissingFolderFails) {
  level_tree t;
  auto r = write_level_file(t.root / "no" / "such" / "x.json", level_doc{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("cannot create"), std::string::npos) << r.message();
}

// ---------------------------------------------------------------------------
// A bare OBJ as a level
// ---------------------------------------------------------------------------

TEST(BareObjLevel, PlacesCameraAndLightFromTheBoxAsPlaced) {
  // Box [-1,2,-3]..[3,4,1]: pivot "base" moves (1,2,-1) to the origin, so the
  // placed box is [-2,0,-2]..[2,2,2]: c = (0,1,0), r = sqrt(16+4+16)/2 = 3.
  const level_doc l = bare_obj_level("assets/bunny.obj", {-1, 2, -3}, {3, 4, 1});
  EXPECT_EQ(l.name, "bunny");
  ASSERT_EQ(l.models.size(), 1u);
  model_doc m;
  m.id = "m1";
  m.asset = "assets/bunny.obj";
  m.color = {0xc8, 0xc8, 0xc8};
  EXPECT_EQ(l.models[0], m);
  EXPECT_EQ(l.models[0].pivot, "base");
  EXPECT_DOUBLE_EQ(l.spawn.position[0], 0);
  EXPECT_DOUBLE_EQ(l.spawn.position[1], 1);
  EXPECT_DOUBLE_EQ(l.spawn.position[2], 7.5);
  EXPECT_EQ(l.spawn.yaw, 0);
  EXPECT_EQ(l.spawn.pitch, 0);
  EXPECT_EQ(l.ambient, 0.1);
  ASSERT_TRUE(l.sun.has_value());
  EXPECT_EQ(*l.sun, (sun_doc{{-0.5, -1, -0.3}, 0.6, white}));
  ASSERT_EQ(l.lights.size(), 1u);
  EXPECT_EQ(l.lights[0].id, "l1");
  EXPECT_DOUBLE_EQ(l.lights[0].position[0], 4.5);
  EXPECT_DOUBLE_EQ(l.lights[0].position[1], 7);
  EXPECT_DOUBLE_EQ(l.lights[0].position[2], 6);
  EXPECT_DOUBLE_EQ(l.lights[0].power, 72);
  EXPECT_EQ(l.lights[0].color, white);
  EXPECT_EQ(l.fov, 60);
  EXPECT_EQ(l.background, (rgb{0x20, 0x24, 0x28}));
  EXPECT_TRUE(l.sprites.empty());
}

TEST(BareObjLevel, IgnoresWhereTheBoxSitsInObjectSpace) {
  // Placed box [-1,0,-2]..[1,1,2]: c = (0,0.5,0), r = sqrt(21)/2, 8r^2 = 42.
  const level_doc l = bare_obj_level("far.obj", {10, 5, 10}, {12, 6, 14});
  const double r = std::sqrt(21.0) / 2;
  EXPECT_DOUBLE_EQ(l.spawn.position[0], 0);
  EXPECT_DOUBLE_EQ(l.spawn.position[1], 0.5);
  EXPECT_DOUBLE_EQ(l.spawn.position[2], 2.5 * r);
  EXPECT_DOUBLE_EQ(l.lights.at(0).position[0], 1.5 * r);
  EXPECT_DOUBLE_EQ(l.lights.at(0).position[1], 0.5 + 2 * r);
  EXPECT_DOUBLE_EQ(l.lights.at(0).position[2], 2 * r);
  EXPECT_DOUBLE_EQ(l.lights.at(0).power, 42);
}

TEST(BareObjLevel, AlwaysMakesAValidLevel) {
  const std::vector<std::pair<vec3, vec3>> boxes = {
      {{-1, 2, -3}, {3, 4, 1}},
      {{1, 1, 1}, {1, 1, 1}},                 // a point
      {{1, 1, 1}, {0, 0, 0}},                 // inverted (an empty mesh)
      {{-1e5, -1e5, -1e5}, {1e5, 1e5, 1e5}},  // power 8 r^2 = 2.4e11, allowed
      {{-1e6, -1e6, -1e6}, {1e6, 1e6, 1e6}},  // power would pass 1e13
      {{0, 0, 0}, {HUGE_VAL, 1, 1}},
  };
  for (const auto& [lo, hi] : boxes) {
    const level_doc l = bare_obj_level("x.obj", lo, hi);
    auto r = parse_level(serialize_level(l), "bare.json");
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_EQ(r->level, l);
    EXPECT_GT(l.lights.at(0).power, 0);
  }
  EXPECT_DOUBLE_EQ(bare_obj_level("p.obj", {1, 1, 1}, {1, 1, 1}).spawn.position[2], 2.5);
  // A 200 km model keeps its full light; a 2000 km one is capped at the limit.
  EXPECT_DOUBLE_EQ(bare_obj_level("h.obj", {-1e5, -1e5, -1e5}, {1e5, 1e5, 1e5}).lights.at(0).power, 8 * 3e10);
  EXPECT_EQ(bare_obj_level("h.obj", {-1e6, -1e6, -1e6}, {1e6, 1e6, 1e6}).lights.at(0).power, 1e13);
}

}  // namespace
}  // namespace roomcast::level
