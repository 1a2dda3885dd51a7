#pragma once

#include <cstdint>
#include <span>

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

// Lights rows [row0, row1) of the frame: every pixel holding a shadow ref gets
// docs/rendering.md "Shadows"' colour, the terms of the lights its point sees
// summed and clamped, times the texel it holds. `frame`: a number no other
// frame of the process has (see surface_cache in shadow_pass.cpp). `maps`
// may be another scene's (see maps_for_frame): they then show its shadows.
void shade_shadowed_rows(const scene& s, const shadow_maps& maps, std::span<const shadow_chunk> chunks,
                         const pixel_rays& rays, const frame_buffers& fb, std::uint64_t frame, int row0,
                         int row1);

}  // namespace roomcast::render::detail
