#pragma once

#include <array>
#include <cstdint>

#include <glm/vec4.hpp>

namespace roomcast::render::detail {

// The clip-space planes a triangle may cross, as bits of an outcode. The
// first six are the view frustum (used to reject); the guard band planes lie
// far outside the viewport and only keep snapped coordinates small, so
// triangles crossing the screen's edges are rarely clipped at all.
enum clip_plane : std::uint32_t {
  plane_near = 1u << 0,
  plane_far = 1u << 1,
  plane_left = 1u << 2,
  plane_right = 1u << 3,
  plane_bottom = 1u << 4,
  plane_top = 1u << 5,
  guard_left = 1u << 8,
  guard_right = 1u << 9,
  guard_bottom = 1u << 10,
  guard_top = 1u << 11,
};
inline constexpr std::uint32_t frustum_planes = 0x3f;
// What must be clipped against: near, far and the guard band.
inline constexpr std::uint32_t clipping_planes = plane_near | plane_far | 0xf00;

// A vertex being clipped: clip-space position and attributes interpolated
// linearly in clip space (which is what keeps them perspective-correct):
// a model's front and back light and its (u, v), or a sprite's (u, v).
struct clip_vertex {
  glm::vec4 pos;
  std::array<float, 8> attr;
};

inline constexpr int max_clipped_vertices = 3 + 6;

struct clip_bounds {
  float near_w;   // w >= near
  float far_w;    // w <= far
  float guard_x;  // |x| <= guard_x w
  float guard_y;
};

std::uint32_t outcode(const glm::vec4& p, const clip_bounds& b);

// Clips the triangle against the planes named in `planes` (Sutherland-Hodgman).
// Writes the convex polygon to `out` and returns its vertex count (0 when
// nothing is left). Each new vertex is interpolated from the edge's inside
// end, so two triangles sharing an edge get the very same clipped vertex.
int clip_triangle(const clip_vertex (&in)[3], std::uint32_t planes, const clip_bounds& b,
                  clip_vertex (&out)[max_clipped_vertices]);

}  // namespace roomcast::render::detail
