#include "server/stream/frame_header.hpp"

#include <gtest/gtest.h>

#include <array>

namespace roomcast::server {
namespace {

TEST(FrameHeader, LittleEndianLayout) {
  frame_header h{0x01020304u, 7, 1280, 720, frame_format::png, 0xaabbccddu, 5, false, std::nullopt};
  std::array<std::uint8_t, frame_header_size> b{};
  write_frame_header(h, b);
  const std::array<std::uint8_t, frame_header_size> want{'R',  'C',  'F',  '1',  4,    3,    2, 1, 7, 0,
                                                         0,    0,    0x00, 0x05, 0xd0, 0x02, 2, 0, 0, 0,
                                                         0xdd, 0xcc, 0xbb, 0xaa, 5,    0,    0, 0};
  EXPECT_EQ(b, want);
  EXPECT_EQ(read_frame_header(b), h);
  set_frame_number(b, 9);
  EXPECT_EQ(read_frame_header(b)->frame, 9u);
}

TEST(FrameHeader, RejectsWhatIsNotAFrame) {
  std::array<std::uint8_t, frame_header_size> b{};
  write_frame_header({}, b);
  EXPECT_TRUE(read_frame_header(b));
  EXPECT_FALSE(read_frame_header(std::span<const std::uint8_t>(b.data(), 27)));
  auto bad = b;
  bad[0] = 'X';
  EXPECT_FALSE(read_frame_header(bad));
  bad = b;
  bad[16] = 4;
  EXPECT_FALSE(read_frame_header(bad));
  bad = b;
  bad[17] = 2;
  EXPECT_FALSE(read_frame_header(bad));
  bad = b;
  bad[18] = 1;
  EXPECT_FALSE(read_frame_header(bad));
}

TEST(FrameHeader, AVideoFrameSaysWhetherItIsAKeyframe) {
  frame_header h{1, 2, 64, 32, frame_format::h264, 10, 20, true, std::nullopt};
  std::array<std::uint8_t, frame_header_size> b{};
  write_frame_header(h, b);
  EXPECT_EQ(b[16], 3);
  EXPECT_EQ(b[17], 1);
  EXPECT_EQ(read_frame_header(b), h);
  h.keyframe = false;
  write_frame_header(h, b);
  EXPECT_EQ(b[17], 0);
  EXPECT_FALSE(read_frame_header(b)->keyframe);
}

TEST(FrameHeader, VersionTwoCarriesTheCameraAndSaysItsSize) {
  frame_header h{3, 4, 640, 360, frame_format::jpeg, 1, 2, false, std::nullopt};
  h.camera = frame_camera{{1.5f, -2.0f, 1e6f}, -179.5f, 45.25f, 60.0f};
  EXPECT_EQ(header_bytes(h), frame_header_camera_size);
  std::array<std::uint8_t, frame_header_camera_size> b{};
  write_frame_header(h, b);
  EXPECT_EQ(b[18], 52);
  EXPECT_EQ(b[19], 0);
  // Position x 1.5f, little-endian IEEE 754 single.
  EXPECT_EQ(b[28], 0x00);
  EXPECT_EQ(b[29], 0x00);
  EXPECT_EQ(b[30], 0xc0);
  EXPECT_EQ(b[31], 0x3f);
  EXPECT_EQ(read_frame_header(b), h);
  set_frame_number(b, 11);
  EXPECT_EQ(read_frame_header(b)->frame, 11u);
  EXPECT_EQ(read_frame_header(b)->camera, h.camera);
  // Cut short of its own size, or of a size no version has: not a frame.
  EXPECT_FALSE(read_frame_header(std::span<const std::uint8_t>(b.data(), 51)));
  auto bad = b;
  bad[18] = 40;
  EXPECT_FALSE(read_frame_header(bad));
}

TEST(FrameHeader, VersionOneHasNoCamera) {
  const frame_header h{1, 2, 64, 32, frame_format::jpeg, 10, 20, false, std::nullopt};
  EXPECT_EQ(header_bytes(h), frame_header_size);
  std::array<std::uint8_t, frame_header_size> b{};
  write_frame_header(h, b);
  EXPECT_EQ(b[18], 0);
  EXPECT_FALSE(read_frame_header(b)->camera);
}

}  // namespace
}  // namespace roomcast::server
