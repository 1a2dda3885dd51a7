#pragma once

#include <cstdint>

#include "renderer/raster_types.hpp"

namespace roomcast::render::detail {

// Which kernels draw the tiles: AVX2 where the processor has it, else the
// portable ones. Both give the same pixels.
enum class simd_level { generic, avx2 };
simd_level active_simd();
simd_level detect_simd_support();
// For tests and benchmarks; asking for AVX2 on a processor without it is ignored.
void force_simd(simd_level level);

// Fills a tile with the background colour and the far-plane depth.
void clear_tile(const frame_buffers& fb, pixel_rect tile, std::uint32_t background, float far_inv_w);

// Draws the part of one triangle that lies in `tile`: top-left fill rule,
// depth test (nearer wins, ties keep what was drawn first), perspective-correct
// Gouraud colour. `tile` lies inside the padded buffers.
void raster_shaded(const frame_buffers& fb, pixel_rect tile, const shaded_triangle& t);

// The same for a model's textured triangle (docs/rendering.md "Textures on
// models"): perspective-correct (u, v), repeat, trilinear filtering with the
// level of detail from each 2x2 pixel block's derivatives, texel times colour.
void raster_mapped(const frame_buffers& fb, pixel_rect tile, const mapped_triangle& t);

// The same for a sprite's half: perspective-correct texture coordinates,
// nearest texel, texels with alpha < 0.5 discarded, colour texel x light.
void raster_textured(const frame_buffers& fb, pixel_rect tile, const textured_triangle& t);

}  // namespace roomcast::render::detail
