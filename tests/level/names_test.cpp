#include "level/names.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "level/level_files.hpp"
#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;
using roomcast::test::temp_dir;

const std::string nul(1, '\0');

TEST(LevelNames, AreLettersDigitsUnderscoresAndDashes) {
  for (const std::string& name :
       std::vector<std::string>{"lab", "default", "Lab_2-x", "0", std::string(64, 'a')})
    EXPECT_TRUE(is_level_name(name)) << name;
  for (const std::string& name :
       std::vector<std::string>{"", "my level", "a.b", ".x", "sub/lab", "../x", "/etc/passwd", "lab.json",
                                "lab" + nul, std::string(65, 'a'), "caf\xc3\xa9", "a\\b"})
    EXPECT_FALSE(is_level_name(name)) << name;
}

TEST(LevelNames, TakeTheFileNameTooAndSayTheRule) {
  EXPECT_EQ(*level_name_of("lab"), "lab");
  EXPECT_EQ(*level_name_of("lab.json"), "lab");
  const std::string rule = " is not a level name (1..64 of A-Z a-z 0-9 _ -, optionally with \".json\")";
  EXPECT_EQ(level_name_of("a.JSON").message(), "\"a.JSON\"" + rule);
  EXPECT_EQ(level_name_of("lab.json.json").message(), "\"lab.json.json\"" + rule);
  EXPECT_EQ(level_name_of(".json").message(), "\".json\"" + rule);
  EXPECT_EQ(level_name_of("../outside/secret").message(), "\"../outside/secret\"" + rule);
  EXPECT_EQ(level_name_of("lab" + nul).message(), "\"lab\\u0000\"" + rule);
  EXPECT_EQ(level_name_of(std::string(100, 'a')).message(), "\"" + std::string(80, 'a') + "...\"" + rule);
}

TEST(LevelNames, AnObjPathInAnyCaseIsABareLevel) {
  EXPECT_TRUE(names_obj_level("cube.obj"));
  EXPECT_TRUE(names_obj_level("assets/X.OBJ"));
  EXPECT_TRUE(names_obj_level("crate.glb"));
  EXPECT_TRUE(names_obj_level("assets/Tower.GLTF"));
  EXPECT_FALSE(names_obj_level("cube"));
  EXPECT_FALSE(names_obj_level("cube.obj.json"));
}

TEST(SessionNames, AreLettersDigitsUnderscoresAndDashes) {
  for (const std::string& name : std::vector<std::string>{"lobby", "lab-2", "A_b", std::string(64, 's')})
    EXPECT_FALSE(check_session_name(name)) << name;
  for (const std::string& name :
       std::vector<std::string>{"", "a/b", "a.b", "..", "my session", std::string(65, 's'), "x" + nul})
    EXPECT_TRUE(check_session_name(name)) << name;
  EXPECT_EQ(check_session_name("a/b"), "\"a/b\" is not a session name (1..64 of A-Z a-z 0-9 _ -)");
  EXPECT_FALSE(is_session_name("a/b"));
  EXPECT_TRUE(is_session_name("lobby"));
}

TEST(AssetKinds, GoByTheExtensionInAnyCase) {
  EXPECT_EQ(asset_kind_of("a.obj"), asset_kind::model);
  EXPECT_EQ(asset_kind_of("X.OBJ"), asset_kind::model);
  EXPECT_EQ(asset_kind_of("a.Mtl"), asset_kind::material);
  EXPECT_EQ(asset_kind_of("dir/a.PNG"), asset_kind::texture);
  EXPECT_EQ(asset_kind_of("a.jpg"), asset_kind::texture);
  EXPECT_EQ(asset_kind_of("a.JPEG"), asset_kind::texture);
  EXPECT_EQ(asset_kind_of("a.gif"), asset_kind::other);
  EXPECT_EQ(asset_kind_of("obj"), asset_kind::other);
}

TEST(UploadNames, ArePlainFileNamesOfAssets) {
  for (const std::string& name : std::vector<std::string>{"house-1_v2.obj", "a.mtl", "a.b.png", "X.OBJ",
                                                          "a.Png", std::string(96, 'n') + ".obj"})
    EXPECT_FALSE(check_upload_name(name)) << name;
  EXPECT_EQ(check_upload_name(""), "\"\" is not an upload name: it must be 1..100 bytes");
  EXPECT_EQ(check_upload_name(std::string(97, 'n') + ".obj"),
            "\"" + std::string(80, 'n') + "...\" is not an upload name: it must be 1..100 bytes");
  EXPECT_EQ(
      check_upload_name("a/b.obj"),
      "\"a/b.obj\" is not an upload name: it may hold only letters, digits, '.', '_' and '-' (no folders)");
  EXPECT_EQ(check_upload_name("a" + nul + ".obj"),
            "\"a\\u0000.obj\" is not an upload name: it may hold only letters, digits, '.', '_' and '-' (no "
            "folders)");
  EXPECT_EQ(check_upload_name(".obj"), "\".obj\" is not an upload name: it may not start with '.'");
  EXPECT_EQ(
      check_upload_name("a.gif"),
      "\"a.gif\" is not an upload name: it must end in .obj, .glb, .gltf, .bin, .mtl, .png, .jpg or .jpeg "
      "(in any case)");
}

// resolve_level is the one reading of a level name for load_level, --level
// and POST /api/sessions.
TEST(ResolveLevel, ALevelNameIsItsFileAndAnObjPathABareLevel) {
  temp_dir dir;
  dir.write("levels/lab.json", "{}");
  dir.write("levels/assets/Box.OBJ", "");
  const fs::path root = fs::canonical(dir.path() / "levels");
  auto lab = resolve_level(root, "lab");
  ASSERT_TRUE(lab) << lab.message();
  EXPECT_EQ(lab->file, root / "lab.json");
  EXPECT_FALSE(lab->bare_obj);
  EXPECT_EQ(resolve_level(root, "lab.json")->file, root / "lab.json");
  auto box = resolve_level(root, "assets/Box.OBJ");
  ASSERT_TRUE(box) << box.message();
  EXPECT_EQ(box->file, root / "assets" / "Box.OBJ");
  EXPECT_TRUE(box->bare_obj);
  // Not there yet is for the caller to say (not_found, or a new file to save).
  EXPECT_EQ(resolve_level(root, "new")->file, root / "new.json");
}

TEST(ResolveLevel, RefusesWhatIsNotALevelNameWithTheNameRule) {
  temp_dir dir;
  dir.write("levels/sub/lab.json", "{}");
  dir.write("levels/my level.json", "{}");
  const fs::path root = fs::canonical(dir.path() / "levels");
  for (const std::string& name :
       std::vector<std::string>{"sub/lab", "my level", "../outside/secret", "/etc/passwd", "a.JSON", ""}) {
    auto r = resolve_level(root, name);
    ASSERT_FALSE(r) << name;
    EXPECT_EQ(r.message(), level_name_of(name).message());
  }
  EXPECT_EQ(resolve_level(root, "../x.obj").message(), "\"../x.obj\" leaves the levels folder");
}

}  // namespace
}  // namespace roomcast::level
