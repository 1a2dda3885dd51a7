#pragma once

#include <cstddef>
#include <cstdint>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "renderer/clipper.hpp"
#include "renderer/lighting.hpp"

namespace roomcast::render::detail {

// What triangle setup reads of every vertex first: small, so rejecting the
// many triangles that cover no pixel touches little memory.
struct vertex_hot {
  std::int32_t sx, sy;  // snapped window position; valid when no clipping plane is crossed
  float inv_w;
  std::uint32_t outcode;
};

// The rest, read only for triangles that are drawn or clipped.
struct vertex_cold {
  glm::vec4 clip;
  float light[6];  // front r, g, b, then back r, g, b; not yet times the base colour
};

// One model's vertices to transform and light.
struct vertex_job {
  const glm::vec3* positions;
  const glm::vec3* normals;
  float mvp[16];  // column-major, as glm stores it
  float world[16];
  float normal[9];
  const light_rig* rig;
  clip_bounds bounds;
  float snap_x, snap_y;  // half the window size in sub-pixels
  vertex_hot* hot;
  vertex_cold* cold;
  // Optional (a shadowed frame's receiving models): per vertex, each light's
  // signed factor, the point lights' N.L/d/max(d^2, 1e-4) then the sun's
  // N.L, point_count + 1 floats a vertex. Positive lights the front side,
  // negative the back; the shadow maps' verdicts take lights back out of
  // `cold.light` with them.
  float* factors = nullptr;
};

// Rounds to the nearest integer (ties to even) for |v| < 2^22, with float
// operations only, so scalar and vector code round the same way.
inline float round_subpixel(float v) {
  constexpr float magic = 12582912.0f;  // 1.5 * 2^23
  return (v + magic) - magic;
}

// Window position of a clip-space point in sub-pixels, before rounding; y = 0
// is the top row. The vertex kernels do the very same operations per lane, so
// a vertex snapped here (after clipping) lands where they put it.
inline void window_position(const glm::vec4& clip, float snap_x, float snap_y, float& fx, float& fy,
                            float& inv_w) {
  const float iw = 1.0f / clip.w;
  fx = clip.x * iw * snap_x + snap_x;
  fy = snap_y - clip.y * iw * snap_y;
  inv_w = iw;
}

// The window position of a point the clipper made, snapped to the sub-pixel
// grid; false, and nothing snapped, when it is not in front of the eye or not
// within the range snapping is exact for. Clipped points lie in the guard band, well inside that range,
// unless coordinates near the float limit (an OBJ vertex at 1e30) lost all
// precision on the way: such a polygon has no place on the screen.
inline bool snap_clipped(const glm::vec4& clip, float snap_x, float snap_y, std::int32_t& sx,
                         std::int32_t& sy, float& inv_w) {
  constexpr float limit = 4194304.0f;  // 2^22, see round_subpixel
  float fx, fy;
  window_position(clip, snap_x, snap_y, fx, fy, inv_w);
  if (!(clip.w > 0.0f && fx > -limit && fx < limit && fy > -limit && fy < limit)) return false;
  sx = std::int32_t(round_subpixel(fx));
  sy = std::int32_t(round_subpixel(fy));
  return true;
}

// Transforms, lights and snaps vertices [begin, end) of the job, with the
// kernels the processor supports best.
void transform_vertices(const vertex_job& job, std::size_t begin, std::size_t end);

}  // namespace roomcast::render::detail
