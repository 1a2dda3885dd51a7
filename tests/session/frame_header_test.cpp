#include "server/session/frame_header.hpp"

#include <gtest/gtest.h>

#include <array>

namespace roomcast::server {
namespace {

TEST(FrameHeader, LittleEndianLayout) {
  frame_header h{0x01020304u, 7, 1280, 720, frame_format::png, 0xaabbccddu, 5};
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
  frame_header h{1, 2, 64, 32, frame_format::h264, 10, 20, true};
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

}  // namespace
}  // namespace roomcast::server
