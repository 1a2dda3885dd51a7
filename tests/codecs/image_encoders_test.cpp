#include "codecs/image_encoders.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "renderer/image_io.hpp"
#include "tests/test_images.hpp"
#include "tests/test_support.hpp"

// The PNG and JPEG encoders and write_image; each encoding is checked by
// decoding it back with renderer/image_io, whose own tests are beside it.
namespace roomcast::render {
namespace {

using test::gradient;
using test::pattern;

double mean_abs_rgb(const image& a, const image& b) {
  double sum = 0;
  for (std::size_t p = 0; p < a.pixel_count(); ++p) {
    for (int c = 0; c < 3; ++c) sum += std::abs(int(a.rgba[p * 4 + c]) - int(b.rgba[p * 4 + c]));
  }
  return sum / (double(a.pixel_count()) * 3);
}

bool contains(const std::vector<std::uint8_t>& bytes, const std::string& text) {
  return std::search(bytes.begin(), bytes.end(), text.begin(), text.end()) != bytes.end();
}

std::vector<std::uint8_t> file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Png, RoundTripsRgb) {
  const image img = pattern(37, 23);
  auto encoded = encode_png(img);
  ASSERT_TRUE(encoded) << encoded.message();
  auto decoded = decode_png(*encoded);
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->width, 37);
  EXPECT_EQ(decoded->height, 23);
  EXPECT_EQ(decoded->rgba, img.rgba);
}

TEST(Png, RoundTripsAtEveryCompressionLevel) {
  const image img = pattern(16, 9);
  for (int level = 0; level <= 9; ++level) {
    auto encoded = encode_png(img, level);
    ASSERT_TRUE(encoded) << "level " << level << ": " << encoded.message();
    auto decoded = decode_png(*encoded);
    ASSERT_TRUE(decoded) << "level " << level << ": " << decoded.message();
    EXPECT_EQ(decoded->rgba, img.rgba) << "level " << level;
  }
}

TEST(Png, HigherCompressionIsNotLarger) {
  const image img = gradient(128, 96);
  auto fast = encode_png(img, 1);
  auto small = encode_png(img, 9);
  ASSERT_TRUE(fast && small);
  EXPECT_LE(small->size(), fast->size());
}

TEST(Png, EncodeDropsAlpha) {
  const image img = pattern(8, 8, /*vary_alpha=*/true);
  auto encoded = encode_png(img);
  ASSERT_TRUE(encoded) << encoded.message();
  auto decoded = decode_png(*encoded);
  ASSERT_TRUE(decoded) << decoded.message();
  for (std::size_t p = 0; p < img.pixel_count(); ++p) {
    for (int c = 0; c < 3; ++c) ASSERT_EQ(decoded->rgba[p * 4 + c], img.rgba[p * 4 + c]) << "pixel " << p;
    ASSERT_EQ(decoded->rgba[p * 4 + 3], 255) << "pixel " << p;
  }
}

TEST(Png, EncodesEightBitRgbWithoutColourSpaceChunks) {
  auto encoded = encode_png(pattern(5, 4));
  ASSERT_TRUE(encoded) << encoded.message();
  // IHDR's data starts at byte 16: width, height, then bit depth and colour type.
  ASSERT_GT(encoded->size(), 26u);
  EXPECT_EQ((*encoded)[24], 8);
  EXPECT_EQ((*encoded)[25], PNG_COLOR_TYPE_RGB);
  for (const char* chunk : {"gAMA", "sRGB", "iCCP", "cHRM", "tRNS"}) {
    EXPECT_FALSE(contains(*encoded, chunk)) << chunk;
  }
}

TEST(Png, EncodeRejectsBadInput) {
  EXPECT_FALSE(encode_png(image{}));
  EXPECT_FALSE(encode_png(pattern(4, 4), 10));
  EXPECT_FALSE(encode_png(pattern(4, 4), -1));
  image broken = pattern(4, 4);
  broken.rgba.pop_back();
  auto r = encode_png(broken);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("4x4"), std::string::npos) << r.message();
}

TEST(Jpeg, RoundTripsCloseToTheOriginal) {
  const image img = gradient(64, 48);
  jpeg_encoder encoder;
  std::vector<std::uint8_t> out;
  auto done = encoder.encode(img, 90, out);
  ASSERT_TRUE(done) << done.message();
  ASSERT_GT(out.size(), 4u);
  EXPECT_EQ(out[0], 0xff);
  EXPECT_EQ(out[1], 0xd8);
  EXPECT_EQ(out[out.size() - 2], 0xff);
  EXPECT_EQ(out[out.size() - 1], 0xd9);
  auto decoded = decode_jpeg(out);
  ASSERT_TRUE(decoded) << decoded.message();
  ASSERT_EQ(decoded->width, 64);
  ASSERT_EQ(decoded->height, 48);
  EXPECT_LT(mean_abs_rgb(img, *decoded), 3.0);
  for (std::size_t p = 0; p < decoded->pixel_count(); ++p) ASSERT_EQ(decoded->rgba[p * 4 + 3], 255);
}

TEST(Jpeg, LowerQualityIsSmallerAndFurther) {
  const image img = pattern(64, 64);
  jpeg_encoder encoder;
  std::vector<std::uint8_t> high;
  std::vector<std::uint8_t> low;
  ASSERT_TRUE(encoder.encode(img, 95, high));
  ASSERT_TRUE(encoder.encode(img, 10, low));
  EXPECT_LT(low.size(), high.size());
  auto high_img = decode_jpeg(high);
  auto low_img = decode_jpeg(low);
  ASSERT_TRUE(high_img && low_img);
  EXPECT_LT(mean_abs_rgb(img, *high_img), mean_abs_rgb(img, *low_img));
}

TEST(Jpeg, EncoderReusesItsOutputAcrossFrames) {
  jpeg_encoder encoder;
  std::vector<std::uint8_t> out;
  ASSERT_TRUE(encoder.encode(gradient(160, 120), 80, out));
  const std::size_t capacity = out.capacity();
  ASSERT_TRUE(encoder.encode(gradient(33, 17), 80, out));
  EXPECT_EQ(out.capacity(), capacity);
  auto decoded = decode_jpeg(out);
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->width, 33);
  EXPECT_EQ(decoded->height, 17);
}

TEST(Jpeg, EncodeRejectsBadQualityAndEmptyImages) {
  jpeg_encoder encoder;
  std::vector<std::uint8_t> out;
  EXPECT_FALSE(encoder.encode(pattern(8, 8), 0, out));
  EXPECT_FALSE(encoder.encode(pattern(8, 8), 101, out));
  EXPECT_FALSE(encoder.encode(image{}, 90, out));
  EXPECT_TRUE(encoder.encode(pattern(8, 8), 1, out));
  EXPECT_TRUE(encoder.encode(pattern(8, 8), 100, out));
}

TEST(WriteImage, WritesPngChosenByExtension) {
  test::temp_dir dir;
  const image img = pattern(9, 7);
  for (const char* name : {"a.png", "b.PNG"}) {
    const auto path = dir.path() / name;
    auto done = write_image(path, img);
    ASSERT_TRUE(done) << done.message();
    const auto bytes = file_bytes(path);
    ASSERT_GT(bytes.size(), 8u);
    EXPECT_EQ(png_sig_cmp(bytes.data(), 0, 8), 0) << name;
    auto back = read_png(path);
    ASSERT_TRUE(back) << back.message();
    EXPECT_EQ(back->rgba, img.rgba) << name;
  }
}

TEST(WriteImage, WritesJpegChosenByExtension) {
  test::temp_dir dir;
  const image img = gradient(40, 30);
  for (const char* name : {"a.jpg", "b.JPEG", "c.Jpg"}) {
    const auto path = dir.path() / name;
    auto done = write_image(path, img, 85);
    ASSERT_TRUE(done) << done.message();
    auto bytes = read_file(path, 1 << 20);
    ASSERT_TRUE(bytes) << bytes.message();
    ASSERT_GT(bytes->size(), 2u);
    EXPECT_EQ((*bytes)[0], 0xff) << name;
    EXPECT_EQ((*bytes)[1], 0xd8) << name;
    auto back = decode_jpeg(*bytes);
    ASSERT_TRUE(back) << back.message();
    EXPECT_EQ(back->width, 40);
    EXPECT_EQ(back->height, 30);
  }
}

TEST(WriteImage, RejectsAnUnknownExtension) {
  test::temp_dir dir;
  const auto path = dir.path() / "frame.bmp";
  auto r = write_image(path, pattern(4, 4));
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(".bmp"), std::string::npos) << r.message();
  EXPECT_FALSE(std::filesystem::exists(path));
  auto none = write_image(dir.path() / "frame", pattern(4, 4));
  ASSERT_FALSE(none);
  EXPECT_NE(none.message().find("frame"), std::string::npos) << none.message();
}

TEST(WriteImage, NamesAFileItCannotWrite) {
  test::temp_dir dir;
  const auto path = dir.path() / "no-such-folder" / "a.png";
  auto r = write_image(path, pattern(4, 4));
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
}

TEST(WriteImage, NamesTheFileWhenTheImageIsBad) {
  test::temp_dir dir;
  const auto path = dir.path() / "empty.jpg";
  auto r = write_image(path, image{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
}

}  // namespace
}  // namespace roomcast::render
