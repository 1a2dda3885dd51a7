#include "renderer/image_io.hpp"
#include "codecs/image_encoders.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <csetjmp>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "tests/test_images.hpp"
#include "tests/test_support.hpp"

namespace roomcast::render {
namespace {

using test::gradient;
using test::pattern;

// What make_png writes: raw rows in PNG's own byte order (packed low depths,
// big-endian 16-bit samples), so each test states the file's exact contents.
struct png_spec {
  int width = 0;
  int height = 0;
  int color_type = PNG_COLOR_TYPE_RGB;
  int bit_depth = 8;
  bool interlaced = false;
  std::vector<std::uint8_t> raw;
  std::vector<png_color> palette;
  std::vector<png_byte> trns_alpha;  // palette entries' alpha
  bool has_trns_color = false;
  png_color_16 trns_color{};
};

struct png_maker {
  png_structp png = nullptr;
  png_infop info = nullptr;
  std::vector<std::uint8_t>* out = nullptr;
};

void append_bytes(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

void no_flush(png_structp) {}

// Only C data behind unchanging pointers is touched after setjmp (see image_io.cpp).
bool write_spec(png_maker* m, const png_spec* s, png_bytep* rows) {
  png_structp png = m->png;
  png_infop info = m->info;
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, m->out, append_bytes, no_flush);
  png_set_IHDR(png, info, png_uint_32(s->width), png_uint_32(s->height), s->bit_depth, s->color_type,
               s->interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  if (!s->palette.empty()) png_set_PLTE(png, info, s->palette.data(), int(s->palette.size()));
  if (!s->trns_alpha.empty() || s->has_trns_color) {
    png_set_tRNS(png, info, s->trns_alpha.empty() ? nullptr : s->trns_alpha.data(), int(s->trns_alpha.size()),
                 s->has_trns_color ? &s->trns_color : nullptr);
  }
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

std::vector<std::uint8_t> make_png(const png_spec& s) {
  const int channels = s.color_type == PNG_COLOR_TYPE_GRAY         ? 1
                       : s.color_type == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
                       : s.color_type == PNG_COLOR_TYPE_RGB        ? 3
                       : s.color_type == PNG_COLOR_TYPE_RGB_ALPHA  ? 4
                                                                   : 1;
  const std::size_t row_bytes = (std::size_t(s.width) * channels * s.bit_depth + 7) / 8;
  if (s.raw.size() != row_bytes * std::size_t(s.height)) return {};
  std::vector<std::uint8_t> out;
  std::vector<std::uint8_t> raw = s.raw;
  std::vector<png_bytep> rows(std::size_t(s.height));
  for (int y = 0; y < s.height; ++y) rows[std::size_t(y)] = &raw[std::size_t(y) * row_bytes];
  png_maker m;
  m.out = &out;
  m.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  m.info = png_create_info_struct(m.png);
  const bool ok = write_spec(&m, &s, rows.data());
  png_destroy_write_struct(&m.png, &m.info);
  if (!ok) out.clear();
  return out;
}

// PNG's CRC-32, for hand-made chunks.
std::uint32_t crc32(const std::uint8_t* data, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= data[i];
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xffffffffu;
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(std::uint8_t(v >> shift));
}

void put_chunk(std::vector<std::uint8_t>& out, const char* type, const std::vector<std::uint8_t>& data) {
  std::vector<std::uint8_t> chunk(type, type + 4);
  chunk.insert(chunk.end(), data.begin(), data.end());
  put_u32(out, std::uint32_t(data.size()));
  out.insert(out.end(), chunk.begin(), chunk.end());
  put_u32(out, crc32(chunk.data(), chunk.size()));
}

// The signature and an IHDR chunk alone: a header that claims any size.
std::vector<std::uint8_t> png_header(std::uint32_t width, std::uint32_t height) {
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> ihdr;
  put_u32(ihdr, width);
  put_u32(ihdr, height);
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8-bit RGB, deflate, no interlace
  put_chunk(out, "IHDR", ihdr);
  return out;
}

std::vector<std::uint8_t> rgba_of(std::initializer_list<int> values) {
  std::vector<std::uint8_t> out;
  for (int v : values) out.push_back(std::uint8_t(v));
  return out;
}

TEST(Png, DecodesGrey) {
  png_spec s;
  s.width = 3;
  s.height = 2;
  s.color_type = PNG_COLOR_TYPE_GRAY;
  s.raw = {0, 100, 255, 7, 8, 9};
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({0, 0, 0, 255, 100, 100, 100, 255, 255, 255, 255, 255,  //
                                    7, 7, 7, 255, 8,   8,   8,   255, 9,   9,   9,   255}));
}

TEST(Png, DecodesOneBitGreyToFullRange) {
  png_spec s;
  s.width = 5;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_GRAY;
  s.bit_depth = 1;
  s.raw = {0b10110000};
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({255, 255, 255, 255, 0,   0,   0, 255, 255, 255,
                                    255, 255, 255, 255, 255, 255, 0, 0,   0,   255}));
}

TEST(Png, DecodesGreyAlpha) {
  png_spec s;
  s.width = 2;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_GRAY_ALPHA;
  s.raw = {50, 200, 255, 0};
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({50, 50, 50, 200, 255, 255, 255, 0}));
}

TEST(Png, DecodesGreyColourKeyAsTransparent) {
  png_spec s;
  s.width = 2;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_GRAY;
  s.raw = {100, 101};
  s.has_trns_color = true;
  s.trns_color.gray = 100;
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({100, 100, 100, 0, 101, 101, 101, 255}));
}

TEST(Png, DecodesPalette) {
  png_spec s;
  s.width = 4;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_PALETTE;
  s.palette = {{255, 0, 0}, {0, 255, 0}, {10, 20, 30}};
  s.raw = {0, 1, 2, 1};
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({255, 0, 0, 255, 0, 255, 0, 255, 10, 20, 30, 255, 0, 255, 0, 255}));
}

TEST(Png, DecodesPackedPaletteWithTrns) {
  png_spec s;
  s.width = 4;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_PALETTE;
  s.bit_depth = 2;
  s.palette = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {10, 11, 12}};
  s.trns_alpha = {0, 128};  // entries past the tRNS list are opaque
  s.raw = {0b00011011};     // indices 0, 1, 2, 3
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({1, 2, 3, 0, 4, 5, 6, 128, 7, 8, 9, 255, 10, 11, 12, 255}));
}

TEST(Png, ScalesSixteenBitRgbToEightBits) {
  png_spec s;
  s.width = 2;
  s.height = 1;
  s.bit_depth = 16;
  // 0xffff, 0x0000, 0x8080 | 0x12ff (4863 / 257 = 18.9), 0x0101, 0xfeff (65279 / 257 = 254.0).
  // Rounding, not dropping the low byte, is what makes 0x12ff 19 rather than 18.
  s.raw = {0xff, 0xff, 0x00, 0x00, 0x80, 0x80, 0x12, 0xff, 0x01, 0x01, 0xfe, 0xff};
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({255, 0, 128, 255, 19, 1, 254, 255}));
}

TEST(Png, ScalesSixteenBitAlpha) {
  png_spec s;
  s.width = 1;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_RGB_ALPHA;
  s.bit_depth = 16;
  s.raw = {0x64, 0x64, 0xc8, 0xc8, 0x00, 0x00, 0x40, 0xf0};  // 100, 200, 0; alpha 16624 / 257 = 64.7
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({100, 200, 0, 65}));
}

TEST(Png, DecodesSixteenBitGreyAlpha) {
  png_spec s;
  s.width = 1;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_GRAY_ALPHA;
  s.bit_depth = 16;
  s.raw = {0x0a, 0x0a, 0xff, 0xff};
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, rgba_of({10, 10, 10, 255}));
}

TEST(Png, DecodesRgbaKeepingAlpha) {
  png_spec s;
  s.width = 2;
  s.height = 1;
  s.color_type = PNG_COLOR_TYPE_RGB_ALPHA;
  s.raw = {1, 2, 3, 4, 250, 251, 252, 0};
  auto decoded = decode_png(make_png(s));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, s.raw);
}

TEST(Png, DecodesInterlaced) {
  const image img = pattern(13, 11);
  png_spec s;
  s.width = 13;
  s.height = 11;
  s.interlaced = true;
  for (std::size_t p = 0; p < img.pixel_count(); ++p) {
    s.raw.insert(s.raw.end(), img.rgba.begin() + long(p * 4), img.rgba.begin() + long(p * 4 + 3));
  }
  const auto bytes = make_png(s);
  ASSERT_FALSE(bytes.empty());
  ASSERT_EQ(bytes[28], PNG_INTERLACE_ADAM7);  // IHDR's interlace byte
  auto decoded = decode_png(bytes);
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->rgba, img.rgba);
}

TEST(Png, RejectsEmptyInput) {
  auto r = decode_png({});
  ASSERT_FALSE(r);
  EXPECT_FALSE(r.message().empty());
}

TEST(Png, RejectsEveryTruncation) {
  auto encoded = encode_png(pattern(6, 5));
  ASSERT_TRUE(encoded) << encoded.message();
  for (std::size_t n = 0; n < encoded->size(); ++n) {
    auto r = decode_png(std::span<const std::uint8_t>(encoded->data(), n));
    EXPECT_FALSE(r) << "a prefix of " << n << " of " << encoded->size() << " bytes decoded";
  }
}

TEST(Png, RejectsCorruptedImageData) {
  auto encoded = encode_png(pattern(6, 5));
  ASSERT_TRUE(encoded) << encoded.message();
  const std::string idat = "IDAT";
  auto at = std::search(encoded->begin(), encoded->end(), idat.begin(), idat.end());
  ASSERT_NE(at, encoded->end());
  *(at + 6) ^= 0x55;  // inside the compressed data, so the CRC no longer matches
  auto r = decode_png(*encoded);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("PNG"), std::string::npos) << r.message();
}

TEST(Png, RejectsRandomBytes) {
  std::mt19937 rng(1234);
  const auto header = png_header(8, 8);
  const std::vector<std::uint8_t> signature(header.begin(), header.begin() + 8);
  for (int i = 0; i < 300; ++i) {
    // A third are pure noise, a third start with the signature, a third with a valid IHDR.
    std::vector<std::uint8_t> bytes = i % 3 == 0   ? std::vector<std::uint8_t>{}
                                      : i % 3 == 1 ? signature
                                                   : header;
    const std::size_t extra = rng() % 400;
    for (std::size_t k = 0; k < extra; ++k) bytes.push_back(std::uint8_t(rng()));
    EXPECT_FALSE(decode_png(bytes)) << "case " << i;
  }
}

TEST(Png, SurvivesSingleByteMutations) {
  auto encoded = encode_png(pattern(7, 6));
  ASSERT_TRUE(encoded) << encoded.message();
  for (std::size_t i = 0; i < encoded->size(); ++i) {
    for (std::uint8_t flip : {0x01, 0x80, 0xff}) {
      auto bytes = *encoded;
      bytes[i] ^= flip;
      auto r = decode_png(bytes);
      // Either an error, or (a change libpng tolerates) a picture of the right size.
      if (r) {
        EXPECT_EQ(r->width, 7) << "byte " << i;
        EXPECT_EQ(r->height, 6) << "byte " << i;
      } else {
        EXPECT_FALSE(r.message().empty());
      }
    }
  }
}

TEST(Png, RejectsMorePixelsThanTheLimit) {
  auto encoded = encode_png(pattern(20, 20));
  ASSERT_TRUE(encoded) << encoded.message();
  image_limits limits;
  limits.max_pixels = 399;
  auto r = decode_png(*encoded, limits);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("20x20"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("399"), std::string::npos) << r.message();
  limits.max_pixels = 400;
  EXPECT_TRUE(decode_png(*encoded, limits));
}

TEST(Png, ChecksAHugeHeaderBeforeAllocating) {
  // 100000 x 100000 RGBA would be 40 GB; the header alone must be refused.
  // libpng reads the header up to the first IDAT, so a token one follows.
  auto bytes = png_header(100000, 100000);
  put_chunk(bytes, "IDAT", {0x78, 0x9c, 0x03, 0x00});
  put_chunk(bytes, "IEND", {});
  auto r = decode_png(bytes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("100000x100000"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find(std::to_string(image_limits{}.max_pixels)), std::string::npos) << r.message();
}

TEST(Png, RejectsMoreBytesThanTheLimit) {
  auto encoded = encode_png(pattern(10, 10));
  ASSERT_TRUE(encoded) << encoded.message();
  image_limits limits;
  limits.max_bytes = encoded->size() - 1;
  auto r = decode_png(*encoded, limits);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(std::to_string(limits.max_bytes)), std::string::npos) << r.message();
  limits.max_bytes = encoded->size();
  EXPECT_TRUE(decode_png(*encoded, limits));
}

TEST(Png, ReadPngNamesAMissingFile) {
  test::temp_dir dir;
  const auto path = dir.path() / "absent.png";
  auto r = read_png(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
}

TEST(Png, ReadPngNamesABrokenFile) {
  test::temp_dir dir;
  const auto path = dir.write("broken.png", "\x89PNG\r\n\x1a\nnot really");
  auto r = read_png(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
}

TEST(Png, ReadPngAppliesTheByteLimitToTheFile) {
  test::temp_dir dir;
  const auto path = dir.path() / "a.png";
  ASSERT_TRUE(write_image(path, pattern(10, 10)));
  image_limits limits;
  limits.max_bytes = 20;
  auto r = read_png(path, limits);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("20"), std::string::npos) << r.message();
}

TEST(Jpeg, DecodeRejectsBrokenInput) {
  EXPECT_FALSE(decode_jpeg({}));
  auto png = encode_png(pattern(8, 8));
  ASSERT_TRUE(png);
  EXPECT_FALSE(decode_jpeg(*png));
  std::mt19937 rng(99);
  for (int i = 0; i < 50; ++i) {
    std::vector<std::uint8_t> bytes = {0xff, 0xd8};
    for (int k = 0; k < 200; ++k) bytes.push_back(std::uint8_t(rng()));
    EXPECT_FALSE(decode_jpeg(bytes)) << "case " << i;
  }
  jpeg_encoder encoder;
  std::vector<std::uint8_t> out;
  ASSERT_TRUE(encoder.encode(gradient(64, 64), 90, out));
  out.resize(out.size() / 2);
  auto r = decode_jpeg(out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("JPEG"), std::string::npos) << r.message();
}

TEST(ReadFile, ReadsWhatWriteFileWrote) {
  test::temp_dir dir;
  const auto path = dir.path() / "data.bin";
  std::vector<std::uint8_t> bytes(200000);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = std::uint8_t(i * 7);
  ASSERT_TRUE(write_file(path, bytes));
  auto back = read_file(path, bytes.size());
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ(*back, bytes);
}

TEST(ReadFile, RejectsAFileOverTheLimit) {
  test::temp_dir dir;
  const auto path = dir.write("big.bin", std::string(100, 'x'));
  auto r = read_file(path, 99);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("99"), std::string::npos) << r.message();
  EXPECT_TRUE(read_file(path, 100));
}

TEST(ReadFile, NamesAMissingFileAndTheReason) {
  test::temp_dir dir;
  const auto path = dir.path() / "gone.bin";
  auto r = read_file(path, 100);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("No such file"), std::string::npos) << r.message();
}

TEST(ReadFile, RejectsAFolder) {
  test::temp_dir dir;
  auto r = read_file(dir.path(), 100);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(dir.path().string()), std::string::npos) << r.message();
}

}  // namespace
}  // namespace roomcast::render
