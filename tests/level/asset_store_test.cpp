#include "level/asset_store.hpp"

#include <gtest/gtest.h>

#include <latch>
#include <string>
#include <thread>
#include <vector>

#include "codecs/image_encoders.hpp"
#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;
using roomcast::test::temp_dir;

constexpr const char* triangle_obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

void write_png(const fs::path& p, int w, int h) {
  render::image img(w, h);
  auto encoded = render::encode_png(img);
  ASSERT_TRUE(encoded.ok()) << encoded.message();
  ASSERT_TRUE(render::write_file(p, *encoded).ok());
}

// What loading `obj` once warns about (a missing MTL library gives more than one line).
// The loader's own warnings for `obj`, with its folder taken out of the
// paths: a store whose root is that folder names files relative to it.
std::vector<std::string> warnings_of_one_load(const fs::path& obj) {
  const fs::path file = fs::canonical(obj);
  auto r = render::load_obj(file);
  EXPECT_TRUE(r.ok()) << r.message();
  EXPECT_FALSE(r ? r->warnings.empty() : true);
  std::vector<std::string> out = r ? r->warnings : std::vector<std::string>{};
  const std::string folder = file.parent_path().string() + "/";
  for (std::string& w : out)
    for (auto at = w.find(folder); at != std::string::npos; at = w.find(folder)) w.erase(at, folder.size());
  return out;
}

TEST(AssetStore, RootIsCanonical) {
  temp_dir dir;
  fs::create_directories(dir.path() / "a");
  asset_store assets(dir.path() / "a" / ".." / ".");
  EXPECT_EQ(assets.root(), fs::canonical(dir.path()));
}

TEST(AssetStore, SameFileTwiceIsTheSameMesh) {
  temp_dir dir;
  const fs::path obj = dir.write("m.obj", triangle_obj);
  asset_store assets(dir.path());
  auto first = assets.mesh(obj);
  auto second = assets.mesh(obj);
  ASSERT_TRUE(first.ok()) << first.message();
  ASSERT_TRUE(second.ok()) << second.message();
  ASSERT_NE(*first, nullptr);
  EXPECT_EQ(*first, *second);
  EXPECT_EQ((*first)->triangle_count(), 1u);
}

TEST(AssetStore, DifferentSpellingsOfAPathShareTheMesh) {
  temp_dir dir;
  const fs::path obj = dir.write("m.obj", triangle_obj);
  fs::create_directories(dir.path() / "a");
  asset_store assets(dir.path());
  auto plain = assets.mesh(obj);
  ASSERT_TRUE(plain.ok()) << plain.message();
  for (const fs::path& spelling :
       {dir.path() / "." / "m.obj", dir.path() / "a" / ".." / "m.obj",
        dir.path() / "no-such" / ".." / "m.obj", fs::path(dir.path().string() + "//m.obj")}) {
    auto again = assets.mesh(spelling);
    ASSERT_TRUE(again.ok()) << spelling << ": " << again.message();
    EXPECT_EQ(*again, *plain) << spelling;
  }
  std::error_code ec;
  fs::create_symlink(obj, dir.path() / "link.obj", ec);
  if (!ec) {
    auto linked = assets.mesh(dir.path() / "link.obj");
    ASSERT_TRUE(linked.ok()) << linked.message();
    EXPECT_EQ(*linked, *plain);
  }
}

TEST(AssetStore, DifferentFilesAreDifferentMeshes) {
  temp_dir dir;
  asset_store assets(dir.path());
  auto a = assets.mesh(dir.write("a.obj", triangle_obj));
  auto b = assets.mesh(dir.write("b.obj", triangle_obj));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NE(*a, *b);
}

TEST(AssetStore, ConcurrentLoadsOfOneFileGiveOneMeshAndOneSetOfWarnings) {
  temp_dir dir;
  // Big enough that the loads overlap; the missing library gives one warning.
  std::string text = "mtllib not-there.mtl\n";
  for (int i = 0; i < 2000; ++i) {
    text += "v " + std::to_string(i) + " 0 0\nv " + std::to_string(i) + " 1 0\nv " + std::to_string(i) +
            " 0 1\nf -3 -2 -1\n";
  }
  const fs::path obj = dir.write("big.obj", text);
  const auto once = warnings_of_one_load(obj);
  for (int round = 0; round < 5; ++round) {
    asset_store assets(dir.path());
    constexpr int thread_count = 8;
    std::vector<std::shared_ptr<const render::mesh>> got(thread_count);
    std::vector<std::string> errors(thread_count);
    std::latch start(thread_count);
    std::vector<std::thread> threads;
    for (int t = 0; t < thread_count; ++t) {
      threads.emplace_back([&, t] {
        start.arrive_and_wait();
        auto r = assets.mesh(obj);
        if (r) {
          got[std::size_t(t)] = *r;
        } else {
          errors[std::size_t(t)] = r.message();
        }
      });
    }
    for (auto& th : threads) th.join();
    for (int t = 0; t < thread_count; ++t) {
      EXPECT_EQ(errors[std::size_t(t)], "") << "thread " << t;
      ASSERT_NE(got[std::size_t(t)], nullptr) << "thread " << t;
      EXPECT_EQ(got[std::size_t(t)], got[0]) << "thread " << t;
    }
    EXPECT_EQ(got[0]->triangle_count(), 2000u);
    auto cached = assets.mesh(obj);
    ASSERT_TRUE(cached.ok());
    EXPECT_EQ(*cached, got[0]);
    EXPECT_EQ(assets.take_warnings(), once) << "round " << round << ": the file's warnings, once";
  }
}

TEST(AssetStore, ConcurrentTextureLoadsGiveOneImage) {
  temp_dir dir;
  write_png(dir.path() / "t.png", 64, 64);
  asset_store assets(dir.path());
  constexpr int thread_count = 8;
  std::vector<std::shared_ptr<const render::image>> got(thread_count);
  std::latch start(thread_count);
  std::vector<std::thread> threads;
  for (int t = 0; t < thread_count; ++t) {
    threads.emplace_back([&, t] {
      start.arrive_and_wait();
      auto r = assets.texture(dir.path() / "t.png");
      if (r) got[std::size_t(t)] = *r;
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < thread_count; ++t) {
    ASSERT_NE(got[std::size_t(t)], nullptr) << "thread " << t;
    EXPECT_EQ(got[std::size_t(t)], got[0]);
  }
}

TEST(AssetStore, WarningsAreCollectedOnceAndTakeWarningsEmptiesThem) {
  temp_dir dir;
  const fs::path obj = dir.write("m.obj", std::string("mtllib not-there.mtl\n") + triangle_obj);
  asset_store assets(dir.path());
  EXPECT_TRUE(assets.take_warnings().empty());
  ASSERT_TRUE(assets.mesh(obj).ok());
  ASSERT_TRUE(assets.mesh(obj).ok());
  const auto warnings = assets.take_warnings();
  EXPECT_EQ(warnings, warnings_of_one_load(obj));
  ASSERT_FALSE(warnings.empty());
  for (const auto& w : warnings) {
    EXPECT_TRUE(w.starts_with("m.obj: ")) << w;
    EXPECT_FALSE(contains(w, dir.path().string())) << w;
  }
  EXPECT_TRUE(contains(warnings[0], "not-there.mtl")) << warnings[0];
  EXPECT_TRUE(assets.take_warnings().empty());
  // A cached mesh brings no warnings back.
  ASSERT_TRUE(assets.mesh(obj).ok());
  EXPECT_TRUE(assets.take_warnings().empty());
}

TEST(AssetStore, WarningsOfSeveralFilesEachNameTheirFile) {
  temp_dir dir;
  const fs::path a = dir.write("a.obj", std::string("mtllib a.mtl\n") + triangle_obj);
  const fs::path b = dir.write("b.obj", std::string("mtllib b.mtl\n") + triangle_obj);
  asset_store assets(dir.path());
  ASSERT_TRUE(assets.mesh(a).ok());
  ASSERT_TRUE(assets.mesh(b).ok());
  // In load order, each file's once.
  auto want = warnings_of_one_load(a);
  const auto of_b = warnings_of_one_load(b);
  want.insert(want.end(), of_b.begin(), of_b.end());
  EXPECT_EQ(assets.take_warnings(), want);
}

TEST(AssetStore, FailedMeshLoadIsNotCached) {
  temp_dir dir;
  const fs::path obj = dir.write("m.obj", "v 0 0 0\nv 1 0 0\nf 0 1 2\n");
  asset_store assets(dir.path());
  auto broken = assets.mesh(obj);
  ASSERT_FALSE(broken.ok());
  EXPECT_TRUE(broken.message().starts_with("m.obj: ")) << broken.message();
  EXPECT_FALSE(contains(broken.message(), dir.path().string())) << broken.message();
  EXPECT_TRUE(contains(broken.message(), "line 3")) << broken.message();
  // Still failing when asked again: the error is reported, not a stale success.
  EXPECT_FALSE(assets.mesh(obj).ok());
  dir.write("m.obj", triangle_obj);
  auto fixed = assets.mesh(obj);
  ASSERT_TRUE(fixed.ok()) << fixed.message();
  EXPECT_EQ((*fixed)->triangle_count(), 1u);
}

TEST(AssetStore, MissingMeshThenWrittenLoads) {
  temp_dir dir;
  asset_store assets(dir.path());
  const fs::path obj = dir.path() / "later.obj";
  auto missing = assets.mesh(obj);
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(contains(missing.message(), "later.obj")) << missing.message();
  EXPECT_FALSE(contains(missing.message(), dir.path().string())) << missing.message();
  dir.write("later.obj", triangle_obj);
  EXPECT_TRUE(assets.mesh(obj).ok());
}

TEST(AssetStore, TexturesAreSharedAndFailuresNotCached) {
  temp_dir dir;
  const fs::path png = dir.path() / "t.png";
  asset_store assets(dir.path());
  auto missing = assets.texture(png);
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(contains(missing.message(), "t.png")) << missing.message();
  dir.write("t.png", "not a png");
  EXPECT_FALSE(assets.texture(png).ok());
  write_png(png, 3, 2);
  auto first = assets.texture(png);
  ASSERT_TRUE(first.ok()) << first.message();
  EXPECT_EQ((*first)->width, 3);
  EXPECT_EQ((*first)->height, 2);
  auto second = assets.texture(dir.path() / "." / "t.png");
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(*first, *second);
}

TEST(AssetStore, LimitsApplyToLoads) {
  temp_dir dir;
  render::obj_limits obj_limits;
  obj_limits.max_triangles = 1;
  render::image_limits image_limits;
  image_limits.max_pixels = 4;
  asset_store assets(dir.path(), obj_limits, image_limits);
  EXPECT_TRUE(assets.mesh(dir.write("one.obj", triangle_obj)).ok());
  EXPECT_FALSE(assets.mesh(dir.write("two.obj", std::string(triangle_obj) + "f 1 3 2\n")).ok());
  write_png(dir.path() / "big.png", 3, 2);
  EXPECT_FALSE(assets.texture(dir.path() / "big.png").ok());
}

TEST(AssetStore, LevelAssetsAreResolvedFromTheLevelsFolderAndLoadedOnce) {
  temp_dir dir;
  dir.write("sub/tri.obj", triangle_obj);
  write_png(dir.path() / "sub" / "t.png", 2, 2);
  asset_store assets(dir.path());
  const auto mesh = assets.level_mesh(dir.path() / "sub", "tri.obj");
  ASSERT_TRUE(mesh.asset) << mesh.message;
  EXPECT_FALSE(mesh.bad_name);
  EXPECT_EQ(mesh.asset, assets.mesh(dir.path() / "sub" / "tri.obj").value());
  EXPECT_EQ(assets.level_mesh(dir.path(), "sub/./tri.obj").asset, mesh.asset);
  const auto texture = assets.level_texture(dir.path(), "sub/t.png");
  ASSERT_TRUE(texture.asset) << texture.message;
  EXPECT_EQ(texture.asset->width, 2);
}

TEST(AssetStore, ALevelAssetNameThatMayNotBeUsedIsToldFromAFileThatDoesNotLoad) {
  temp_dir dir;
  dir.write("sub/tri.obj", triangle_obj);
  dir.write("sub/broken.obj", "v 0 0 0\nf 1 2 3\n");
  asset_store assets(dir.path() / "sub");
  for (const char* name : {"../outside.obj", "/etc/hosts", ""}) {
    SCOPED_TRACE(name);
    const auto r = assets.level_mesh(assets.root(), name);
    EXPECT_FALSE(r.asset);
    EXPECT_TRUE(r.bad_name);
    EXPECT_FALSE(r.message.empty());
  }
  EXPECT_EQ(assets.level_mesh(assets.root(), "../tri.obj").message,
            "\"../tri.obj\" leaves the levels folder");
  for (const char* name : {"missing.obj", "broken.obj"}) {
    SCOPED_TRACE(name);
    const auto r = assets.level_mesh(assets.root(), name);
    EXPECT_FALSE(r.asset);
    EXPECT_FALSE(r.bad_name);
    EXPECT_TRUE(contains(r.message, name)) << r.message;
  }
  const auto texture = assets.level_texture(assets.root(), "tri.obj");
  EXPECT_FALSE(texture.asset);
  EXPECT_FALSE(texture.bad_name);
}

}  // namespace
}  // namespace roomcast::level
