#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "renderer/raster_types.hpp"
#include "renderer/scene.hpp"
#include "renderer/shadow_maps.hpp"

namespace roomcast::render::detail {

// In a shadowed frame the tiles draw a receiving model's triangles in white
// (so a pixel holds its texel alone) and write, in place of the model's id,
// these bits with the triangle's chunk and its place in the chunk; the
// shading pass then lights each such pixel and puts the model's id back.
inline constexpr std::uint32_t shadow_ref_bits = 0xc0000000u;
inline constexpr int shadow_ref_local_bits = 12;  // a chunk holds at most 4096 triangles
inline constexpr std::uint32_t shadow_ref_max_chunks = 1u << 18;

inline std::uint32_t shadow_ref(std::uint32_t chunk, std::uint32_t local) {
  return shadow_ref_bits | chunk << shadow_ref_local_bits | local;
}

// What the pass needs of a chunk: its model, placed, and its first triangle.
struct shadow_chunk {
  const model_instance* model;
  std::size_t model_index;  // in the scene's models
  glm::mat4 world;
  glm::mat3 normal;
  std::uint32_t first_triangle;
};

// The eye ray through pixel centre (x + 0.5, y + 0.5) is eye + t (ray00 + x
// ray_dx + y ray_dy), t > 0.
struct pixel_rays {
  glm::vec3 eye, ray00, ray_dx, ray_dy;
};

// The triangle a run of pixels shows, set up once for the run: its plane and
// barycentric frame in world space, its base colour, and per light the
// unclamped terms of its three corners on the side the eye sees.
struct shadow_surface {
  std::uint64_t frame = 0;
  std::uint32_t ref = 0;
  std::uint32_t id = 0;
  glm::vec3 p0{0.0f}, e1{0.0f}, e2{0.0f}, n{0.0f};  // n: unit geometric normal
  float d00 = 0, d01 = 0, d11 = 0, inv_den = 0;
  // At each corner: the ambient term and the terms of the lights that reach
  // the whole triangle, summed (they need no lookup).
  glm::vec3 sure[3];
  // The lights that reach part of it: which (the point lights, then the sun),
  // C x colour x power, the unit normal on the light's side, and the factor
  // at each corner (max(0, N.L)/max(d^2, 1e-4), or max(0, N.L) for the sun).
  struct partial {
    std::size_t light;
    glm::vec3 color;
    glm::vec3 normal;
    float k[3];
  };
  std::vector<partial> partly;
};

// Lights the pixels of row y that show surface `f` (their ids its ref) in
// the group of eight from column x (a multiple of 8) on, and in the groups
// after it while a whole group shows `f`, eight at a time, as
// shade_shadowed_rows does one by one: with the kernels the processor
// supports best.
void shade_lanes(const shadow_surface& f, const shadow_maps& maps, std::size_t point_count,
                 const pixel_rays& rays, const frame_buffers& fb, int y, int x);

// Lights rows [row0, row1) of the frame: every pixel holding a shadow ref gets
// docs/rendering.md "Shadows"' colour, the terms of the lights its point sees
// summed and clamped, times the texel it holds; with `shortcuts`, runs of
// eight pixels of one triangle go through shade_lanes and the lights the
// maps classified for a whole triangle are not looked up (without, every
// pixel looks up every light that reaches it). `frame`: a number no other
// frame of the process has (see surface_cache in shadow_pass.cpp). `maps`
// may be another scene's (see maps_for_frame): they then show its shadows.
void shade_shadowed_rows(const scene& s, const shadow_maps& maps, std::span<const shadow_chunk> chunks,
                         const pixel_rays& rays, const frame_buffers& fb, std::uint64_t frame, int row0,
                         int row1, bool shortcuts = true);

}  // namespace roomcast::render::detail
