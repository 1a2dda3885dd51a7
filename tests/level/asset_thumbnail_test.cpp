// The asset browser's thumbnails as level/ draws them: the size, an image's
// fit into the square, a model's triangles, and files that give none.

#include "level/asset_thumbnail.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;
using roomcast::test::temp_dir;

render::image solid(int w, int h, std::uint8_t r, std::uint8_t a = 255) {
  render::image img(w, h);
  for (std::size_t i = 0; i < img.pixel_count(); ++i) {
    img.rgba[i * 4] = r;
    img.rgba[i * 4 + 3] = a;
  }
  return img;
}

TEST(FitImage, KeepsTheAspectCentredOnTheBackground) {
  const render::image out = fit_image(solid(60, 20, 200), 30);
  ASSERT_EQ(out.width, 30);
  ASSERT_EQ(out.height, 30);
  // 60x20 scaled to 30x10, rows 10..19.
  EXPECT_EQ(out.pixel(15, 15)[0], 200);
  EXPECT_EQ(out.pixel(15, 9)[0], 32);
  EXPECT_EQ(out.pixel(15, 20)[0], 32);
  for (std::size_t i = 0; i < out.pixel_count(); ++i) EXPECT_EQ(out.rgba[i * 4 + 3], 255);
}

TEST(FitImage, NeverScalesUpAndShowsTheBackgroundThroughTransparency) {
  const render::image small = fit_image(solid(4, 4, 250, 0), 16);
  EXPECT_EQ(small.pixel(6, 6)[0], 32);  // transparent: the background
  EXPECT_EQ(small.pixel(0, 0)[0], 32);
  const render::image half = fit_image(solid(4, 4, 255, 255), 16);
  EXPECT_EQ(half.pixel(6, 6)[0], 255);  // the 4x4 stays 4x4, centred at 6..9
  EXPECT_EQ(half.pixel(5, 5)[0], 32);
  EXPECT_EQ(fit_image(render::image{}, 8).width, 8);
}

TEST(MakeThumbnail, AModelIsDrawnAtTheSizeWithItsTriangles) {
  temp_dir dir;
  const fs::path obj = dir.write("tri.obj", "v -1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  asset_store assets(dir.path());
  auto t = make_thumbnail(fs::canonical(obj), assets, 32);
  ASSERT_TRUE(t) << t.message();
  EXPECT_EQ(t->picture.width, 32);
  EXPECT_EQ(t->picture.height, 32);
  EXPECT_EQ(t->triangles, 1u);
  // Something was drawn over the background.
  const auto* corner = t->picture.pixel(0, 0);
  bool drawn = false;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) drawn |= t->picture.pixel(x, y)[0] != corner[0];
  EXPECT_TRUE(drawn);
}

TEST(MakeThumbnail, OtherFilesAndBrokenOnesAreErrorsNamingTheFile) {
  temp_dir dir;
  const fs::path notes = dir.write("notes.mtl", "newmtl a\n");
  const fs::path bad = dir.write("bad.obj", "v 0 0 0\nf 1 2 7\n");
  const fs::path png = dir.write("bad.png", "not a png");
  asset_store assets(dir.path());
  for (const fs::path& f : {notes, bad, png}) {
    auto t = make_thumbnail(fs::canonical(f), assets);
    ASSERT_FALSE(t) << f;
    EXPECT_NE(t.message().find(f.filename().string()), std::string::npos) << t.message();
    EXPECT_EQ(t.message().find(dir.path().string()), std::string::npos) << t.message();
  }
}

TEST(FileIdentity, ChangesWithTheContent) {
  temp_dir dir;
  const fs::path f = dir.write("a.obj", "v 0 0 0\n");
  auto a = identity_of(f);
  ASSERT_TRUE(a) << a.message();
  EXPECT_EQ(a->bytes, 8u);
  dir.write("a.obj", "v 0 0 0\nv 1 1 1\n");
  auto b = identity_of(f);
  ASSERT_TRUE(b);
  EXPECT_FALSE(*a == *b);
  EXPECT_FALSE(identity_of(dir.path() / "none.obj"));
}

}  // namespace
}  // namespace roomcast::level
