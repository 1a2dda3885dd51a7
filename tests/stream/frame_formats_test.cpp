#include "server/stream/frame_formats.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

namespace roomcast::server {
namespace {

render::image grey_picture() {
  render::image img;
  img.resize(64, 32);
  std::fill(img.rgba.begin(), img.rgba.end(), std::uint8_t(128));
  return img;
}

TEST(FrameFormats, EachFormatHasOneEntryFoundByItsName) {
  std::set<std::string> names;
  for (const frame_format_spec& s : frame_formats()) {
    EXPECT_TRUE(names.insert(std::string(s.name)).second) << s.name << " twice";
    const frame_format_spec* found = find_frame_format(s.name);
    ASSERT_NE(found, nullptr) << s.name;
    EXPECT_EQ(found->format, s.format);
    EXPECT_EQ(spec_of(s.format).name, s.name);
  }
  EXPECT_EQ(names, (std::set<std::string>{"jpeg", "png", "h264"}));
  EXPECT_EQ(find_frame_format("webp"), nullptr);
  EXPECT_EQ(find_frame_format("JPEG"), nullptr);
}

TEST(FrameFormats, OnlyTheVideoStreamIsAStream) {
  view_settings v;
  for (const frame_format_spec& s : frame_formats()) {
    v.format = s.format;
    EXPECT_EQ(is_video(v), s.format == frame_format::h264) << s.name;
  }
}

TEST(FrameFormats, EachPictureFormatEncodesItsOwnBytes) {
  const render::image img = grey_picture();
  render::jpeg_encoder jpeg;
  view_settings view;
  view.width = img.width;
  view.height = img.height;
  std::vector<std::uint8_t> out;
  auto r = spec_of(frame_format::jpeg).encode({img, view, jpeg}, out);
  ASSERT_TRUE(r) << r.message();
  ASSERT_GE(out.size(), 3u);
  EXPECT_EQ(out[0], 0xFF);  // the JPEG start-of-image marker
  EXPECT_EQ(out[1], 0xD8);
  r = spec_of(frame_format::png).encode({img, view, jpeg}, out);
  ASSERT_TRUE(r) << r.message();
  ASSERT_GE(out.size(), 8u);
  EXPECT_EQ(std::string(out.begin() + 1, out.begin() + 4), "PNG");
}

TEST(FrameFormats, AVideoFrameNeedsItsStream) {
  const render::image img = grey_picture();
  render::jpeg_encoder jpeg;
  const view_settings view;
  std::vector<std::uint8_t> out;
  const auto r = spec_of(frame_format::h264).encode({img, view, jpeg}, out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("without its stream"), std::string::npos);
}

TEST(FrameFormats, AVideoFrameComesFromTheClientsEncoder) {
  const render::image img = grey_picture();
  render::jpeg_encoder jpeg;
  const view_settings view;
  video_stream stream;
  std::vector<std::uint8_t> out;
  const auto r = spec_of(frame_format::h264).encode({img, view, jpeg, &stream, true, 500}, out);
  ASSERT_TRUE(r) << r.message();
  EXPECT_TRUE(*r);  // the first frame of a stream is a keyframe
  EXPECT_FALSE(out.empty());
}

}  // namespace
}  // namespace roomcast::server
