// The handles overlay on its own: ids that name kind and axis, drawing only
// where and when asked, the arrow where the projection puts it, constant
// size on screen.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "renderer/handles.hpp"
#include "renderer/transform.hpp"

namespace roomcast::render {
namespace {

constexpr int w = 160, h = 120;
constexpr double fov = 60;
const camera eye{{0.0f, 0.0f, 4.0f}, 0.0f, 0.0f};

struct frame {
  image color{w, h};
  std::vector<std::uint32_t> ids = std::vector<std::uint32_t>(std::size_t(w) * h, 7);
  int count(std::uint32_t id) const { return int(std::count(ids.begin(), ids.end(), id)); }
};

glm::dvec2 pixel_of(const glm::dvec3& p) {
  const glm::dvec4 c = projection_matrix(fov, double(w) / h) * view_matrix(eye) * glm::dvec4(p, 1.0);
  return {(c.x / c.w * 0.5 + 0.5) * w, (0.5 - c.y / c.w * 0.5) * h};
}

TEST(HandleOverlay, IdsNameTheirKindAndAxisAndNothingElse) {
  for (handle_kind k : {handle_kind::translate, handle_kind::rotate, handle_kind::scale})
    for (int a = 0; a <= int(handle_axis::xyz); ++a) {
      const auto back = handle_of(handle_id(k, handle_axis(a)));
      ASSERT_TRUE(back);
      EXPECT_EQ(back->first, k);
      EXPECT_EQ(back->second, handle_axis(a));
    }
  EXPECT_FALSE(handle_of(1));
  EXPECT_FALSE(handle_of(light_id_bit | 1));
  EXPECT_FALSE(handle_of(handle_id_bit | 0x0f));  // kind 0 (none) is no handle
  EXPECT_EQ(parse_handle_kind("rotate"), handle_kind::rotate);
  EXPECT_FALSE(parse_handle_kind("shear"));
}

TEST(HandleOverlay, NoneDrawsNothing) {
  frame f;
  const auto before = f.color.rgba;
  draw_handles(f.color, f.ids, eye, fov, handle_set{});
  draw_light_markers(f.color, f.ids, eye, fov, {});
  EXPECT_EQ(f.color.rgba, before);
  EXPECT_EQ(f.count(7), w * h);
}

TEST(HandleOverlay, TheXArrowLiesAlongTheProjectedAxis) {
  frame f;
  handle_set hs;
  hs.kind = handle_kind::translate;
  draw_handles(f.color, f.ids, eye, fov, hs);
  const std::uint32_t x_id = handle_id(handle_kind::translate, handle_axis::x);
  const double len = handle_length(eye, fov, hs.centre);
  const glm::dvec2 mid = pixel_of({len / 2, 0, 0});
  EXPECT_EQ(f.ids[std::size_t(mid.y) * w + std::size_t(mid.x)], x_id);
  EXPECT_GT(f.count(handle_id(handle_kind::translate, handle_axis::xy)), 0);
  // Seen end on, the z arrow is too short to drag and is left out.
  EXPECT_EQ(f.count(handle_id(handle_kind::translate, handle_axis::z)), 0);
  // Nothing beyond the tip.
  const glm::dvec2 past = pixel_of({len * 1.2, 0, 0});
  EXPECT_EQ(f.ids[std::size_t(past.y) * w + std::size_t(past.x)], 7u);
}

TEST(HandleOverlay, KeepTheirSizeOnScreenAtAnyDistance) {
  int counts[2];
  for (int i = 0; i < 2; ++i) {
    frame f;
    handle_set hs;
    hs.kind = handle_kind::rotate;
    hs.centre = {0, 0, i == 0 ? 0.0 : -6.0};
    draw_handles(f.color, f.ids, eye, fov, hs);
    counts[i] = f.count(handle_id(handle_kind::rotate, handle_axis::z));
  }
  EXPECT_GT(counts[0], 50);
  EXPECT_NEAR(counts[0], counts[1], counts[0] * 0.1);
}

TEST(HandleOverlay, ALightMarkerIsADiscInItsColourWithItsId) {
  frame f;
  const light_marker l{{0.5, 0.5, 0}, 10, 20, 250, light_id_bit | 3};
  draw_light_markers(f.color, f.ids, eye, fov, {&l, 1});
  const glm::dvec2 c = pixel_of(l.position);
  EXPECT_EQ(f.ids[std::size_t(c.y) * w + std::size_t(c.x)], l.id);
  const std::uint8_t* p = f.color.pixel(int(c.x), int(c.y));
  EXPECT_EQ(p[2], 250);
  EXPECT_GE(f.count(l.id), 40);  // at least a 4 px radius
}

}  // namespace
}  // namespace roomcast::render
