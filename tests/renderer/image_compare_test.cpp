#include "renderer/image_compare.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

namespace roomcast::render {
namespace {

image filled(int w, int h, std::array<std::uint8_t, 4> rgba) {
  image img(w, h);
  for (std::size_t p = 0; p < img.pixel_count(); ++p) {
    for (int c = 0; c < 4; ++c) img.rgba[p * 4 + c] = rgba[c];
  }
  return img;
}

std::array<int, 4> pixel_of(const image& img, int x, int y) {
  const std::uint8_t* p = img.pixel(x, y);
  return {p[0], p[1], p[2], p[3]};
}

TEST(Compare, IdenticalImagesAreExact) {
  const image a = filled(5, 4, {10, 200, 30, 255});
  auto d = compare_images(a, a);
  ASSERT_TRUE(d) << d.message();
  EXPECT_EQ(d->psnr_db, 99.0);
  EXPECT_EQ(d->max_abs, 0);
  EXPECT_EQ(d->mean_abs, 0.0);
  EXPECT_EQ(d->pct_pixels_over_16, 0.0);
}

TEST(Compare, IgnoresAlpha) {
  const image a = filled(3, 3, {1, 2, 3, 255});
  const image b = filled(3, 3, {1, 2, 3, 0});
  auto d = compare_images(a, b);
  ASSERT_TRUE(d) << d.message();
  EXPECT_EQ(d->psnr_db, 99.0);
  EXPECT_EQ(d->max_abs, 0);
}

TEST(Compare, MeasuresASingleChannelDifference) {
  const image a = filled(2, 2, {0, 0, 0, 255});
  image b = a;
  b.pixel(1, 0)[0] = 20;
  auto d = compare_images(a, b);
  ASSERT_TRUE(d) << d.message();
  // 12 values, one off by 20: MSE = 400 / 12, PSNR = 10 log10(65025 * 12 / 400).
  EXPECT_NEAR(d->psnr_db, 32.902016, 1e-5);
  EXPECT_EQ(d->max_abs, 20);
  EXPECT_NEAR(d->mean_abs, 20.0 / 12.0, 1e-12);
  EXPECT_NEAR(d->pct_pixels_over_16, 25.0, 1e-12);
}

TEST(Compare, CountsOnlyDifferencesOver16) {
  const image a = filled(2, 1, {100, 100, 100, 255});
  image b = a;
  b.pixel(0, 0)[1] = 116;  // 16: not counted
  b.pixel(1, 0)[2] = 83;   // 17: counted
  auto d = compare_images(a, b);
  ASSERT_TRUE(d) << d.message();
  // MSE = (16^2 + 17^2) / 6 = 545 / 6.
  EXPECT_NEAR(d->psnr_db, 28.548351, 1e-5);
  EXPECT_EQ(d->max_abs, 17);
  EXPECT_NEAR(d->mean_abs, 33.0 / 6.0, 1e-12);
  EXPECT_NEAR(d->pct_pixels_over_16, 50.0, 1e-12);
}

TEST(Compare, CountsAPixelOnceAcrossChannels) {
  const image a = filled(4, 1, {0, 0, 0, 255});
  image b = a;
  b.pixel(2, 0)[0] = 30;
  b.pixel(2, 0)[1] = 40;
  b.pixel(2, 0)[2] = 50;
  auto d = compare_images(a, b);
  ASSERT_TRUE(d) << d.message();
  EXPECT_EQ(d->max_abs, 50);
  EXPECT_NEAR(d->pct_pixels_over_16, 25.0, 1e-12);
  EXPECT_NEAR(d->mean_abs, 120.0 / 12.0, 1e-12);
}

TEST(Compare, CapsPsnrAt99) {
  // One value off by 1 in three million would be 112.9 dB.
  const image a = filled(1000, 1000, {50, 50, 50, 255});
  image b = a;
  b.pixel(500, 500)[2] = 51;
  auto d = compare_images(a, b);
  ASSERT_TRUE(d) << d.message();
  EXPECT_EQ(d->psnr_db, 99.0);
  EXPECT_EQ(d->max_abs, 1);
  EXPECT_GT(d->mean_abs, 0.0);
}

TEST(Compare, RejectsDifferentSizes) {
  auto d = compare_images(image(3, 2), image(2, 3));
  ASSERT_FALSE(d);
  EXPECT_NE(d.message().find("3x2"), std::string::npos) << d.message();
  EXPECT_NE(d.message().find("2x3"), std::string::npos) << d.message();
}

TEST(Compare, RejectsAMalformedBuffer) {
  image a(2, 2);
  image b(2, 2);
  b.rgba.resize(3);
  EXPECT_FALSE(compare_images(a, b));
}

TEST(DifferenceImage, ShowsEqualPixelsAtAQuarterOfTheLuminance) {
  const image a = filled(1, 1, {200, 100, 50, 255});
  const image d = difference_image(a, a);
  ASSERT_EQ(d.width, 1);
  ASSERT_EQ(d.height, 1);
  // (299 * 200 + 587 * 100 + 114 * 50) / 4000 = 124200 / 4000 = 31.
  EXPECT_EQ(pixel_of(d, 0, 0), (std::array<int, 4>{31, 31, 31, 255}));
}

TEST(DifferenceImage, ShowsSmallDifferencesInRed) {
  const image a = filled(2, 1, {100, 100, 100, 255});
  image b = a;
  b.pixel(0, 0)[0] = 101;  // 1
  b.pixel(1, 0)[2] = 84;   // 16
  const image d = difference_image(a, b);
  EXPECT_EQ(pixel_of(d, 0, 0), (std::array<int, 4>{135, 0, 0, 255}));
  EXPECT_EQ(pixel_of(d, 1, 0), (std::array<int, 4>{240, 0, 0, 255}));
}

TEST(DifferenceImage, ShowsLargeDifferencesInYellowToWhite) {
  const image a = filled(2, 1, {0, 0, 0, 255});
  image b = a;
  b.pixel(0, 0)[1] = 17;
  b.pixel(1, 0)[0] = 255;
  b.pixel(1, 0)[1] = 3;
  const image d = difference_image(a, b);
  EXPECT_EQ(pixel_of(d, 0, 0), (std::array<int, 4>{255, 255, 17, 255}));
  EXPECT_EQ(pixel_of(d, 1, 0), (std::array<int, 4>{255, 255, 255, 255}));
}

TEST(DifferenceImage, IgnoresAlpha) {
  const image a = filled(1, 1, {40, 40, 40, 255});
  const image b = filled(1, 1, {40, 40, 40, 7});
  const image d = difference_image(a, b);
  // 40 * 1000 / 4000 = 10: the pixel counts as equal.
  EXPECT_EQ(pixel_of(d, 0, 0), (std::array<int, 4>{10, 10, 10, 255}));
}

TEST(DifferenceImage, IsEmptyForDifferentSizes) {
  const image d = difference_image(image(3, 2), image(2, 3));
  EXPECT_EQ(d.width, 0);
  EXPECT_EQ(d.height, 0);
  EXPECT_TRUE(d.rgba.empty());
}

}  // namespace
}  // namespace roomcast::render
