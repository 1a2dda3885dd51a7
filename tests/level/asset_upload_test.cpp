#include "level/asset_upload.hpp"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "level/asset_store.hpp"
#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;
using roomcast::test::models_dir;
using roomcast::test::read_file;
using roomcast::test::temp_dir;
using status = upload_outcome::status;

const std::string triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

TEST(AssetUpload, AGlbIsCheckedAsTheRendererLoadsIt) {
  temp_dir dir;
  auto stored = store_upload(dir.path(), "crate.glb", read_file(models_dir() / "gltf" / "crate.glb"));
  EXPECT_EQ(stored.result, status::stored) << stored.message;
  EXPECT_EQ(stored.asset, "assets/uploads/crate.glb");
  auto junk = store_upload(dir.path(), "junk.glb", "glTF but not really");
  EXPECT_EQ(junk.result, status::invalid_file);
  EXPECT_NE(junk.message.find("junk.glb: "), std::string::npos) << junk.message;
}

TEST(AssetUpload, AGltfLoadsWithTheBufferUploadedBeforeIt) {
  temp_dir dir;
  const std::string gltf = read_file(models_dir() / "gltf" / "tower.gltf");
  auto early = store_upload(dir.path(), "tower.gltf", gltf);
  EXPECT_EQ(early.result, status::invalid_file);  // tower.bin is not there yet
  EXPECT_NE(early.message.find("tower.bin"), std::string::npos) << early.message;
  EXPECT_EQ(store_upload(dir.path(), "tower.bin", read_file(models_dir() / "gltf" / "tower.bin")).result,
            status::stored);
  auto stored = store_upload(dir.path(), "tower.gltf", gltf);
  EXPECT_EQ(stored.result, status::stored) << stored.message;
  ASSERT_EQ(stored.warnings.size(), 1u);  // what it does not draw
}

TEST(AssetUpload, ReplaceSwapsTheFileAndTheStoreReadsTheNewOneOnceToldToForget) {
  temp_dir dir;
  ASSERT_EQ(store_upload(dir.path(), "m.obj", triangle).result, status::stored);
  EXPECT_EQ(store_upload(dir.path(), "m.obj", quad).result, status::exists);
  asset_store assets(dir.path());
  const fs::path file = assets.root() / "assets/uploads/m.obj";
  auto before = assets.mesh(file);
  ASSERT_TRUE(before);
  EXPECT_EQ((*before)->triangle_count(), 1u);

  auto replaced = replace_upload(dir.path(), "m.obj", quad);
  EXPECT_EQ(replaced.result, status::stored) << replaced.message;
  EXPECT_EQ(read_file(file), quad);
  EXPECT_EQ((*assets.mesh(file))->triangle_count(), 1u);  // still the one loaded
  assets.forget(file);
  EXPECT_EQ((*assets.mesh(file))->triangle_count(), 2u);
  EXPECT_EQ((*before)->triangle_count(), 1u);  // whoever holds the old mesh keeps it

  EXPECT_EQ(replace_upload(dir.path(), "m.obj", "f 1 2 3\n").result, status::invalid_file);
  EXPECT_EQ(read_file(file), quad);
  EXPECT_EQ(replace_upload(dir.path(), "none.obj", quad).result, status::not_found);
  EXPECT_EQ(replace_upload(dir.path(), "../m.obj", quad).result, status::invalid_name);
}

TEST(AssetUpload, DeleteRemovesOnlyAnUploadedFile) {
  temp_dir dir;
  ASSERT_EQ(store_upload(dir.path(), "m.obj", triangle).result, status::stored);
  dir.write("outside.obj", triangle);
  fs::create_symlink(dir.path() / "outside.obj", dir.path() / "assets/uploads/link.obj");
  EXPECT_EQ(delete_upload(dir.path(), "link.obj").result, status::not_found);
  EXPECT_TRUE(fs::exists(dir.path() / "outside.obj"));
  auto deleted = delete_upload(dir.path(), "m.obj");
  EXPECT_EQ(deleted.result, status::stored) << deleted.message;
  EXPECT_EQ(deleted.asset, "assets/uploads/m.obj");
  EXPECT_FALSE(fs::exists(dir.path() / "assets/uploads/m.obj"));
  EXPECT_EQ(delete_upload(dir.path(), "m.obj").result, status::not_found);
  EXPECT_EQ(delete_upload(dir.path(), "a/b.obj").result, status::invalid_name);
}

TEST(AssetUpload, ForgettingAnImageDropsTheMeshesThatMayHoldIt) {
  temp_dir dir;
  fs::copy_file(models_dir() / "gltf" / "crate.glb", dir.path() / "crate.glb");
  asset_store assets(dir.path());
  auto first = assets.mesh(assets.root() / "crate.glb");
  ASSERT_TRUE(first);
  assets.forget(assets.root() / "some.png");
  auto again = assets.mesh(assets.root() / "crate.glb");
  ASSERT_TRUE(again);
  EXPECT_NE(*first, *again);
}

}  // namespace
}  // namespace roomcast::level
