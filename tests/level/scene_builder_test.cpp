#include "level/scene_builder.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <boost/json.hpp>

#include "codecs/image_encoders.hpp"
#include "renderer/image_io.hpp"
#include "renderer/obj_loader.hpp"
#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;
using roomcast::test::temp_dir;

constexpr const char* quad_obj = "v -0.5 0 0\nv 0.5 0 0\nv 0.5 1 0\nv -0.5 1 0\nf 1 2 3 4\n";

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void expect_vec_eq(const glm::vec3& got, const glm::vec3& want) {
  EXPECT_FLOAT_EQ(got.x, want.x);
  EXPECT_FLOAT_EQ(got.y, want.y);
  EXPECT_FLOAT_EQ(got.z, want.z);
}

// A 2x3 RGBA texture written as a PNG.
void write_png(const fs::path& p) {
  render::image img(2, 3);
  for (auto& b : img.rgba) b = 200;
  auto encoded = render::encode_png(img);
  ASSERT_TRUE(encoded.ok()) << encoded.message();
  ASSERT_TRUE(render::write_file(p, *encoded).ok());
}

// Opens and builds `file` under `root`, failing the test on either error.
struct opened_and_built {
  asset_store assets;
  result<opened_level> opened;
  result<built_scene> built;
  opened_and_built(const fs::path& root, const fs::path& file)
      : assets(root),
        opened(open_level(file, assets)),
        built(opened ? build_scene(opened->level, opened->level_dir, assets)
                     : result<built_scene>(opened.err())) {}
};

TEST(SceneBuilder, DefaultLevelBuildsEveryModelLightAndSprite) {
  const fs::path root = roomcast::test::source_dir() / "levels";
  const fs::path file = root / "default.json";
  const boost::json::object json = boost::json::parse(read_all(file)).as_object();
  const auto& models = json.at("models").as_array();
  const auto& lights = json.at("lights").as_array();
  const auto& sprites = json.at("sprites").as_array();

  opened_and_built b(root, file);
  ASSERT_TRUE(b.opened.ok()) << b.opened.message();
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  EXPECT_TRUE(b.opened->warnings.empty());
  EXPECT_EQ(b.opened->level_dir, fs::canonical(root));
  const render::scene& s = b.built->scene;
  ASSERT_EQ(s.models.size(), models.size());
  ASSERT_EQ(s.lights.size(), lights.size());
  ASSERT_EQ(s.sprites.size(), sprites.size());
  ASSERT_TRUE(s.sun.has_value());
  EXPECT_FLOAT_EQ(s.ambient, float(json.at("ambient").to_number<double>()));

  // Models of one asset share its mesh; different assets have different meshes.
  std::map<std::string, const render::mesh*> by_asset;
  for (std::size_t i = 0; i < models.size(); ++i) {
    const std::string asset(models[i].as_object().at("asset").as_string());
    const auto& m = s.models[i];
    ASSERT_NE(m.mesh, nullptr) << asset;
    EXPECT_GT(m.mesh->triangle_count(), 0u) << asset;
    EXPECT_EQ(m.id, std::uint32_t(i + 1));
    auto [it, first] = by_asset.emplace(asset, m.mesh.get());
    EXPECT_EQ(it->second, m.mesh.get()) << asset << " loaded twice";
    if (first) {
      for (const auto& [other, mesh] : by_asset)
        if (other != asset) {
          EXPECT_NE(mesh, m.mesh.get()) << asset << " and " << other;
        }
    }
  }
  EXPECT_LT(by_asset.size(), models.size()) << "the default level should reuse an asset";

  for (std::size_t i = 0; i < sprites.size(); ++i) {
    const auto& sp = s.sprites[i];
    ASSERT_NE(sp.texture, nullptr);
    EXPECT_GT(sp.texture->width, 0);
    EXPECT_GT(sp.texture->height, 0);
    EXPECT_EQ(sp.texture->rgba.size(), sp.texture->pixel_count() * 4);
    EXPECT_EQ(sp.id, sprite_id_bit | std::uint32_t(i + 1));
    const auto& pos = sprites[i].as_object().at("position").as_array();
    expect_vec_eq(sp.position, {float(pos[0].to_number<double>()), float(pos[1].to_number<double>()),
                                float(pos[2].to_number<double>())});
  }
}

TEST(SceneBuilder, ColoursPositionsAndSettingsAreConverted) {
  temp_dir dir;
  dir.write("quad.obj", quad_obj);
  write_png(dir.path() / "t.png");
  const fs::path file = dir.write("level.json", R"({
    "models":[{"asset":"quad.obj","position":[1,2,3],"rotation":[10,20,30],"scale":[2,3,4],
               "color":"#ff8000","pivot":"center","backface_cull":true},
              {"asset":"quad.obj","pivot":"origin"},
              {"asset":"quad.obj"}],
    "sprites":[{"texture":"t.png","position":[4,5,6],"size":[0.5,1.5],"billboard":false,"yaw":30}],
    "lights":[{"position":[7,8,9],"power":3,"color":"#0080ff"}],
    "sun":{"direction":[0,-1,1],"power":0.5,"color":"#ff0000"},
    "ambient":0.25,"fov":75,"background":"#102030",
    "spawn":{"position":[1,1.5,2],"yaw":45,"pitch":-10}})");
  opened_and_built b(dir.path(), file);
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  const render::scene& s = b.built->scene;
  ASSERT_EQ(s.models.size(), 3u);
  const auto& m = s.models[0];
  expect_vec_eq(m.position, {1, 2, 3});
  expect_vec_eq(m.rotation, {10, 20, 30});
  expect_vec_eq(m.scale, {2, 3, 4});
  expect_vec_eq(m.color, {1, 128.0f / 255.0f, 0});
  EXPECT_EQ(m.pivot, render::pivot_mode::center);
  EXPECT_TRUE(m.backface_cull);
  EXPECT_EQ(s.models[1].pivot, render::pivot_mode::origin);
  EXPECT_EQ(s.models[2].pivot, render::pivot_mode::base);
  EXPECT_FALSE(s.models[2].backface_cull);
  // The default colour #c8c8c8.
  expect_vec_eq(s.models[2].color, glm::vec3(200.0f / 255.0f));
  EXPECT_EQ(s.models[0].mesh, s.models[2].mesh);

  ASSERT_EQ(s.sprites.size(), 1u);
  const auto& sp = s.sprites[0];
  expect_vec_eq(sp.position, {4, 5, 6});
  EXPECT_FLOAT_EQ(sp.size.x, 0.5f);
  EXPECT_FLOAT_EQ(sp.size.y, 1.5f);
  EXPECT_FALSE(sp.billboard);
  EXPECT_FLOAT_EQ(sp.yaw, 30.0f);
  ASSERT_NE(sp.texture, nullptr);
  EXPECT_EQ(sp.texture->width, 2);
  EXPECT_EQ(sp.texture->height, 3);
  EXPECT_EQ(sp.id, sprite_id_bit | 1u);

  ASSERT_EQ(s.lights.size(), 1u);
  expect_vec_eq(s.lights[0].position, {7, 8, 9});
  EXPECT_FLOAT_EQ(s.lights[0].power, 3.0f);
  expect_vec_eq(s.lights[0].color, {0, 128.0f / 255.0f, 1});
  ASSERT_TRUE(s.sun.has_value());
  expect_vec_eq(s.sun->direction, {0, -1, 1});
  EXPECT_FLOAT_EQ(s.sun->power, 0.5f);
  expect_vec_eq(s.sun->color, {1, 0, 0});
  EXPECT_FLOAT_EQ(s.ambient, 0.25f);
  EXPECT_FLOAT_EQ(s.fov, 75.0f);
  expect_vec_eq(s.background, {16.0f / 255.0f, 32.0f / 255.0f, 48.0f / 255.0f});

  const render::camera& spawn = b.built->spawn;
  expect_vec_eq(spawn.position, {1, 1.5f, 2});
  EXPECT_FLOAT_EQ(spawn.yaw, 45.0f);
  EXPECT_FLOAT_EQ(spawn.pitch, -10.0f);
}

TEST(SceneBuilder, ModelTextureOverrideIsDecodedOnceAndShared) {
  temp_dir dir;
  dir.write("quad.obj", quad_obj);
  write_png(dir.path() / "t.png");
  opened_and_built b(dir.path(), dir.write("level.json", R"({"models":[{"asset":"quad.obj","texture":"t.png"},
    {"asset":"quad.obj"},{"asset":"quad.obj","texture":"./t.png"}]})"));
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  const auto& models = b.built->scene.models;
  ASSERT_NE(models[0].texture_override, nullptr);
  EXPECT_EQ(models[0].texture_override->width(), 2);
  EXPECT_EQ(models[0].texture_override->height(), 3);
  EXPECT_EQ(models[1].texture_override, nullptr);
  EXPECT_EQ(models[2].texture_override, models[0].texture_override);
  // Counted once in the level's texture memory.
  EXPECT_EQ(scene_texture_bytes(b.built->scene), models[0].texture_override->bytes());
  EXPECT_TRUE(b.built->warnings.empty());
}

TEST(SceneBuilder, ModelTextureThatCannotBeHadIsAWarning) {
  temp_dir dir;
  dir.write("quad.obj", quad_obj);
  dir.write("broken.png", "no PNG at all");
  opened_and_built b(dir.path(),
                     dir.write("level.json", R"({"models":[{"asset":"quad.obj","texture":"gone.png"},
    {"asset":"quad.obj","texture":"broken.png"}]})"));
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  EXPECT_EQ(b.built->scene.models[0].texture_override, nullptr);
  EXPECT_EQ(b.built->scene.models[1].texture_override, nullptr);
  const auto& w = b.built->warnings;
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].rfind("models[0].texture: ", 0), 0u) << w[0];
  EXPECT_TRUE(contains(w[0], "gone.png")) << w[0];
  EXPECT_EQ(w[1].rfind("models[1].texture: ", 0), 0u) << w[1];
  EXPECT_TRUE(contains(w[1], "broken.png")) << w[1];
  EXPECT_FALSE(contains(w[0] + w[1], dir.path().string())) << w[0] << w[1];
}

TEST(SceneBuilder, LevelWithoutSunHasNone) {
  temp_dir dir;
  dir.write("quad.obj", quad_obj);
  opened_and_built b(dir.path(), dir.write("level.json", R"({"models":[{"asset":"quad.obj"}]})"));
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  EXPECT_FALSE(b.built->scene.sun.has_value());
  EXPECT_TRUE(b.built->scene.sprites.empty());
  EXPECT_TRUE(b.built->scene.lights.empty());
}

TEST(SceneBuilder, BareObjOpensAsTheBareObjLevel) {
  temp_dir dir;
  // A box from (-1, 2, -3) to (3, 4, 5); the unused vertex still counts.
  const fs::path obj = dir.write("Box.OBJ", "v -1 2 -3\nv 3 2 -3\nv 3 4 -3\nv 3 4 5\nf 1 2 3\n");
  opened_and_built b(dir.path(), obj);
  ASSERT_TRUE(b.opened.ok()) << b.opened.message();
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  level_doc want = bare_obj_level("Box.OBJ", {-1, 2, -3}, {3, 4, 5});
  want.name = "Box";
  EXPECT_EQ(b.opened->level, want);
  EXPECT_EQ(b.opened->level_dir, fs::canonical(dir.path()));
  const render::scene& s = b.built->scene;
  ASSERT_EQ(s.models.size(), 1u);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_TRUE(s.sun.has_value());
  EXPECT_EQ(s.models[0].mesh->triangle_count(), 1u);
  EXPECT_EQ(s.models[0].pivot, render::pivot_mode::base);
  // Camera from the box: centre (0, 1, 0) as placed, radius sqrt(4²+2²+8²)/2.
  const float r = std::sqrt(84.0f) / 2;
  expect_vec_eq(b.built->spawn.position, {0, 1, 2.5f * r});
  EXPECT_FLOAT_EQ(b.built->spawn.yaw, 0.0f);
  EXPECT_FLOAT_EQ(b.built->spawn.pitch, 0.0f);
  // The OBJ was loaded once, for the box and the model.
  auto again = b.assets.mesh(fs::canonical(obj));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, s.models[0].mesh);
}

TEST(SceneBuilder, BareGlbOpensAsTheBareModelLevel) {
  temp_dir dir;
  fs::copy_file(roomcast::test::models_dir() / "gltf" / "crate.glb", dir.path() / "crate.glb");
  opened_and_built b(dir.path(), dir.path() / "crate.glb");
  ASSERT_TRUE(b.opened.ok()) << b.opened.message();
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  // The cube from (-0.5, -0.5, -0.5) to (0.5, 0.5, 0.5).
  level_doc want = bare_obj_level("crate.glb", {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  want.name = "crate";
  EXPECT_EQ(b.opened->level, want);
  ASSERT_EQ(b.built->scene.models.size(), 1u);
  EXPECT_EQ(b.built->scene.models[0].mesh->triangle_count(), 12u);
  EXPECT_TRUE(b.built->scene.models[0].mesh->textured());
}

TEST(SceneBuilder, BrokenBareObjIsAnErrorNamingTheFile) {
  temp_dir dir;
  asset_store assets(dir.path());
  auto r = open_level(dir.write("junk.obj", "not an obj\n"), assets);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.message(), "junk.obj")) << r.message();
}

TEST(SceneBuilder, AssetPathsAreRelativeToTheLevelFile) {
  temp_dir dir;
  dir.write("assets/quad.obj", quad_obj);
  opened_and_built b(dir.path(),
                     dir.write("sub/level.json", R"({"models":[{"asset":"../assets/quad.obj"}]})"));
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  EXPECT_EQ(b.opened->level_dir, fs::canonical(dir.path() / "sub"));
  EXPECT_EQ(b.built->scene.models.at(0).mesh->triangle_count(), 2u);
}

TEST(SceneBuilder, MissingAssetIsAnErrorNamingTheField) {
  temp_dir dir;
  dir.write("quad.obj", quad_obj);
  opened_and_built b(dir.path(),
                     dir.write("level.json", R"({"models":[{"asset":"quad.obj"},{"asset":"gone.obj"}]})"));
  ASSERT_TRUE(b.opened.ok()) << b.opened.message();
  ASSERT_FALSE(b.built.ok());
  EXPECT_EQ(b.built.message().rfind("models[1].asset: ", 0), 0u) << b.built.message();
  EXPECT_TRUE(contains(b.built.message(), "gone.obj")) << b.built.message();
}

TEST(SceneBuilder, AssetLeavingTheRootIsRefused) {
  temp_dir dir;
  dir.write("x.obj", quad_obj);
  const fs::path root = dir.path() / "root";
  fs::create_directories(root);
  asset_store assets(root);

  // By the level file's check when opening...
  auto opened = open_level(dir.write("root/level.json", R"({"models":[{"asset":"../x.obj"}]})"), assets);
  ASSERT_FALSE(opened.ok());
  EXPECT_TRUE(contains(opened.message(), "models[0].asset")) << opened.message();
  EXPECT_TRUE(contains(opened.message(), "leaves the levels folder")) << opened.message();

  // ...and again by build_scene, for documents that did not come from a file.
  level_doc level;
  level.models.push_back(model_doc{});
  level.models[0].asset = "../x.obj";
  auto built = build_scene(level, root, assets);
  ASSERT_FALSE(built.ok());
  EXPECT_EQ(built.message(), "models[0].asset: \"../x.obj\" leaves the levels folder");

  // A symlink inside the root that leads out is refused the same way.
  std::error_code ec;
  fs::create_symlink(dir.path() / "x.obj", root / "link.obj", ec);
  if (!ec) {
    level.models[0].asset = "link.obj";
    auto linked = build_scene(level, root, assets);
    ASSERT_FALSE(linked.ok());
    EXPECT_TRUE(contains(linked.message(), "leaves the levels folder")) << linked.message();
  }
}

TEST(SceneBuilder, BrokenObjIsAnErrorNamingTheFileAndLine) {
  temp_dir dir;
  dir.write("bad.obj", "# a comment\nv 0 0 0\nv 1 0 0\nf 0 1 2\n");
  opened_and_built b(dir.path(), dir.write("level.json", R"({"models":[{"asset":"bad.obj"}]})"));
  ASSERT_TRUE(b.opened.ok()) << b.opened.message();
  ASSERT_FALSE(b.built.ok());
  EXPECT_TRUE(contains(b.built.message(), "models[0].asset")) << b.built.message();
  EXPECT_TRUE(contains(b.built.message(), "bad.obj")) << b.built.message();
  EXPECT_TRUE(contains(b.built.message(), "line 4")) << b.built.message();
}

TEST(SceneBuilder, MissingTextureIsAnErrorNamingTheField) {
  temp_dir dir;
  write_png(dir.path() / "t.png");
  opened_and_built b(dir.path(),
                     dir.write("level.json", R"({"sprites":[{"texture":"t.png","position":[0,0,0]},
                                                        {"texture":"gone.png","position":[0,0,0]}]})"));
  ASSERT_TRUE(b.opened.ok()) << b.opened.message();
  ASSERT_FALSE(b.built.ok());
  EXPECT_EQ(b.built.message().rfind("sprites[1].texture: ", 0), 0u) << b.built.message();
  EXPECT_TRUE(contains(b.built.message(), "gone.png")) << b.built.message();
}

TEST(SceneBuilder, TextureThatIsNotAPngIsAnErrorNamingTheField) {
  temp_dir dir;
  dir.write("t.png", "not a png");
  opened_and_built b(dir.path(),
                     dir.write("level.json", R"({"sprites":[{"texture":"t.png","position":[0,0,0]}]})"));
  ASSERT_FALSE(b.built.ok());
  EXPECT_TRUE(contains(b.built.message(), "sprites[0].texture")) << b.built.message();
}

TEST(SceneBuilder, LoaderWarningsAreReturnedOnce) {
  temp_dir dir;
  dir.write("quad.obj", std::string("mtllib not-there.mtl\n") + quad_obj);
  const fs::path file = dir.write("level.json", R"({"models":[{"asset":"quad.obj"},{"asset":"quad.obj"}]})");
  opened_and_built b(dir.path(), file);
  ASSERT_TRUE(b.built.ok()) << b.built.message();
  // Those of one load of the file, although two models use it.
  auto once = render::load_obj(fs::canonical(dir.path() / "quad.obj"));
  ASSERT_TRUE(once.ok());
  ASSERT_FALSE(once->warnings.empty());
  ASSERT_EQ(b.built->warnings.size(), once->warnings.size());
  const std::string folder = fs::canonical(dir.path()).string() + "/";
  for (std::size_t i = 0; i < once->warnings.size(); ++i) {
    std::string want = once->warnings[i];  // named relative to the levels folder
    for (auto at = want.find(folder); at != std::string::npos; at = want.find(folder))
      want.erase(at, folder.size());
    EXPECT_EQ(b.built->warnings[i], want);
  }
  EXPECT_TRUE(contains(b.built->warnings[0], "not-there.mtl")) << b.built->warnings[0];
  // Building again reuses the loaded mesh, and its warnings were already given.
  auto rebuilt = build_scene(b.opened->level, b.opened->level_dir, b.assets);
  ASSERT_TRUE(rebuilt.ok());
  EXPECT_TRUE(rebuilt->warnings.empty());
  EXPECT_EQ(rebuilt->scene.models[0].mesh, b.built->scene.models[0].mesh);
}

TEST(SceneBuilder, UnknownFieldWarningsComeFromOpenLevel) {
  temp_dir dir;
  dir.write("quad.obj", quad_obj);
  asset_store assets(dir.path());
  auto r =
      open_level(dir.write("level.json", R"({"models":[{"asset":"quad.obj","colour":"#fff"}]})"), assets);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_TRUE(contains(r->warnings[0], "colour")) << r->warnings[0];
}

TEST(SceneBuilder, LevelOutsideTheRootIsRefused) {
  temp_dir dir;
  dir.write("quad.obj", quad_obj);
  fs::create_directories(dir.path() / "root");
  asset_store assets(dir.path() / "root");
  auto json = open_level(dir.write("level.json", R"({"models":[{"asset":"quad.obj"}]})"), assets);
  EXPECT_FALSE(json.ok());
  auto obj = open_level(dir.path() / "quad.obj", assets);
  EXPECT_FALSE(obj.ok());
}

}  // namespace
}  // namespace roomcast::level
