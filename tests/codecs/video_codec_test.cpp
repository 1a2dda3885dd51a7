#include "codecs/video_codec.hpp"

#include <gtest/gtest.h>

namespace roomcast::render {
namespace {

// A picture with edges and gradients that shift with `t`, like a camera moving.
image test_image(int w, int h, int t) {
  image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = std::uint8_t((x + 2 * t) * 255 / (w + 2 * t));
      p[1] = std::uint8_t(((x + t) / 16 + y / 16) % 2 ? 200 : 40);
      p[2] = std::uint8_t(y * 255 / h);
      p[3] = 255;
    }
  return img;
}

class VideoCodec : public ::testing::TestWithParam<video_codec> {};

TEST_P(VideoCodec, FirstFrameIsAKeyframeAndTheStreamDecodesBack) {
  auto enc = make_video_encoder(GetParam(), {128, 96, 800, 30});
  ASSERT_TRUE(enc) << enc.message();
  auto dec = make_video_decoder(GetParam());
  ASSERT_TRUE(dec) << dec.message();
  yuv_picture source, back;
  std::vector<std::uint8_t> bits;
  for (int i = 0; i < 10; ++i) {
    rgba_to_yuv(test_image(128, 96, i), source);
    auto key = (*enc)->encode(source, false, bits);
    ASSERT_TRUE(key) << key.message();
    EXPECT_EQ(*key, i == 0) << "frame " << i;
    auto got = (*dec)->decode(bits, back);
    ASSERT_TRUE(got) << got.message();
    ASSERT_TRUE(*got);
    ASSERT_EQ(back.width, 128);
    ASSERT_EQ(back.height, 96);
    EXPECT_GT(yuv_ssim(source, back), 0.9) << "frame " << i;
  }
}

TEST_P(VideoCodec, AKeyframeWhenAskedThatDecodesWithoutTheFramesBefore) {
  auto enc = make_video_encoder(GetParam(), {64, 64, 500, 30});
  ASSERT_TRUE(enc) << enc.message();
  yuv_picture source, back;
  std::vector<std::uint8_t> bits;
  for (int i = 0; i < 3; ++i) {
    rgba_to_yuv(test_image(64, 64, i), source);
    ASSERT_TRUE((*enc)->encode(source, false, bits));
  }
  auto key = (*enc)->encode(source, true, bits);
  ASSERT_TRUE(key);
  EXPECT_TRUE(*key);
  // A decoder that joins here (after a decode error) shows the picture.
  auto dec = make_video_decoder(GetParam());
  ASSERT_TRUE(dec);
  auto got = (*dec)->decode(bits, back);
  ASSERT_TRUE(got) << got.message();
  EXPECT_TRUE(*got);
}

TEST_P(VideoCodec, RefusesAnOddSizeAndAPictureOfAnotherSize) {
  EXPECT_FALSE(make_video_encoder(GetParam(), {65, 64, 500, 30}));
  auto enc = make_video_encoder(GetParam(), {64, 64, 500, 30});
  ASSERT_TRUE(enc);
  yuv_picture other;
  rgba_to_yuv(test_image(32, 32, 0), other);
  std::vector<std::uint8_t> bits;
  EXPECT_FALSE((*enc)->encode(other, false, bits));
}

TEST_P(VideoCodec, GarbageIsADecodeErrorNotACrash) {
  auto dec = make_video_decoder(GetParam());
  ASSERT_TRUE(dec);
  std::vector<std::uint8_t> junk(300);
  for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = std::uint8_t(i * 37 + 11);
  yuv_picture out;
  auto got = (*dec)->decode(junk, out);
  if (got) {
    EXPECT_FALSE(*got);
  }
}

INSTANTIATE_TEST_SUITE_P(Codecs, VideoCodec, ::testing::Values(video_codec::h264, video_codec::vp8),
                         [](const auto& info) { return std::string(codec_name(info.param)); });

TEST(YuvPicture, RgbaRoundTripIsClose) {
  const image src = test_image(64, 32, 0);
  yuv_picture yuv;
  rgba_to_yuv(src, yuv);
  image back;
  yuv_to_rgba(yuv, back);
  ASSERT_EQ(back.width, 64);
  ASSERT_EQ(back.height, 32);
  yuv_picture again;
  rgba_to_yuv(back, again);
  EXPECT_GT(yuv_ssim(yuv, again), 0.95);
  EXPECT_GT(yuv_psnr(yuv, again), 30.0);
}

}  // namespace
}  // namespace roomcast::render
