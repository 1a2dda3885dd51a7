#include "renderer/outline.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

namespace roomcast::render {
namespace {

// A grey 12x10 frame whose ids show object 7 as the rectangle x 2..9, y 2..7.
struct fixture {
  image frame{12, 10};
  std::vector<std::uint32_t> ids = std::vector<std::uint32_t>(12 * 10, 0);
  fixture() {
    for (std::size_t i = 0; i < frame.pixel_count(); ++i) {
      frame.rgba[i * 4 + 0] = frame.rgba[i * 4 + 1] = frame.rgba[i * 4 + 2] = 100;
      frame.rgba[i * 4 + 3] = 255;
    }
    for (int y = 2; y <= 7; ++y)
      for (int x = 2; x <= 9; ++x) ids[std::size_t(y) * 12 + std::size_t(x)] = 7;
  }
  std::array<int, 3> at(int x, int y) const {
    const std::uint8_t* p = frame.pixel(x, y);
    return {p[0], p[1], p[2]};
  }
};

TEST(Outline, RimOfTheMarkedObjectTakesTheColourAndItsInsideIsTinted) {
  fixture f;
  const outline_mark mark{7, 250, 20, 40};
  draw_outlines(f.frame, f.ids, std::span(&mark, 1));
  // The rim: within outline_width (2) of another id.
  EXPECT_EQ(f.at(2, 4), (std::array{250, 20, 40}));
  EXPECT_EQ(f.at(3, 4), (std::array{250, 20, 40}));
  EXPECT_EQ(f.at(9, 7), (std::array{250, 20, 40}));
  EXPECT_EQ(f.at(5, 6), (std::array{250, 20, 40}));
  // Inside (x 4..7, y 4..5): tinted, not replaced.
  const auto inside = f.at(5, 4);
  EXPECT_GT(inside[0], 100);
  EXPECT_LT(inside[0], 250);
  EXPECT_LT(inside[1], 100);
  EXPECT_EQ(inside, f.at(6, 5));
  // Around it: untouched, alpha too.
  EXPECT_EQ(f.at(1, 4), (std::array{100, 100, 100}));
  EXPECT_EQ(f.at(0, 0), (std::array{100, 100, 100}));
  EXPECT_EQ(f.frame.pixel(2, 4)[3], 255);
}

TEST(Outline, OtherIdsAndTheBackgroundAreLeftAlone) {
  fixture f;
  f.ids[0] = 9;  // another object in the corner
  const outline_mark mark{9, 0, 0, 255};
  draw_outlines(f.frame, f.ids, std::span(&mark, 1));
  EXPECT_EQ(f.at(0, 0), (std::array{0, 0, 255}));  // a one-pixel object is all rim
  EXPECT_EQ(f.at(5, 4), (std::array{100, 100, 100}));
  EXPECT_EQ(f.at(2, 2), (std::array{100, 100, 100}));

  fixture g;
  const outline_mark background{0, 0, 0, 255};
  draw_outlines(g.frame, g.ids, std::span(&background, 1));
  EXPECT_EQ(g.at(0, 0), (std::array{100, 100, 100}));
}

TEST(Outline, TheFrameBorderIsNotARim) {
  fixture f;
  std::fill(f.ids.begin(), f.ids.end(), 7);  // the object fills the frame
  const outline_mark mark{7, 250, 20, 40};
  draw_outlines(f.frame, f.ids, std::span(&mark, 1));
  EXPECT_NE(f.at(0, 0), (std::array{250, 20, 40}));
  EXPECT_NE(f.at(11, 9), (std::array{250, 20, 40}));
  EXPECT_EQ(f.at(0, 0), f.at(6, 5));
}

TEST(Outline, AnIdBufferOfAnotherSizeChangesNothing) {
  fixture f;
  const image before = f.frame;
  f.ids.pop_back();
  const outline_mark mark{7, 250, 20, 40};
  draw_outlines(f.frame, f.ids, std::span(&mark, 1));
  EXPECT_EQ(f.frame.rgba, before.rgba);
}

}  // namespace
}  // namespace roomcast::render
