#pragma once

#include <cstdint>

#include "renderer/image.hpp"
#include "renderer/texture.hpp"

namespace roomcast::render::detail {

// Sub-pixel precision of snapped window coordinates: 8 bits, as llvmpipe.
inline constexpr int subpixel_bits = 8;
inline constexpr int subpixel_one = 1 << subpixel_bits;

// Screen tiles: the unit of parallel rasterization and of binning.
inline constexpr int tile_size = 64;
// Pixel blocks: the unit of coverage tests and of SIMD.
inline constexpr int block_size = 8;
static_assert(tile_size % block_size == 0);

// A triangle ready to rasterize: snapped window coordinates (y down), wound so
// that its edge functions are positive inside, with 1/w and the colour of the
// side that faces the camera, already clamped to [0, 1].
struct shaded_triangle {
  std::int32_t x[3];
  std::int32_t y[3];
  float inv_w[3];
  float r[3], g[3], b[3];
  std::uint32_t id;
};

// A model's triangle whose material has a texture: the shaded triangle and
// each vertex's (u, v), for the textured path of the tile kernels.
struct mapped_triangle {
  shaded_triangle shade;
  float u[3], v[3];
  const render::texture* texture;
};

// A sprite's half: the same, with texture coordinates and one light colour.
struct textured_triangle {
  std::int32_t x[3];
  std::int32_t y[3];
  float inv_w[3];
  float u[3], v[3];
  float light[3];
  const image* texture;
  std::uint32_t id;
};

// The frame's pixels while it is drawn: width and height padded to whole
// blocks so a block never needs a bounds check.
struct frame_buffers {
  int width = 0, height = 0;  // the visible size
  int stride = 0;             // padded width
  int padded_height = 0;
  std::uint32_t* color = nullptr;  // packed RGBA, R in the low byte
  float* depth = nullptr;          // 1/w; larger is nearer
  std::uint32_t* ids = nullptr;    // optional
  // Optional coarse depth: per 8x8 block, a value no larger than the depth of
  // any of its pixels (the farthest 1/w drawn there, or less). A triangle no
  // nearer than that anywhere cannot pass the depth test in the block, which
  // is then skipped whole. Depth only ever grows, so a stale value stays a
  // valid bound.
  float* block_depth = nullptr;
  int block_stride = 0;  // blocks per row: stride / block_size
};

// A rectangle of pixels, [x0, x1) x [y0, y1).
struct pixel_rect {
  int x0, y0, x1, y1;
};

}  // namespace roomcast::render::detail
