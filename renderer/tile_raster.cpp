#include "renderer/tile_raster.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>

namespace roomcast::render::detail {

namespace avx2 {
void raster_shaded(const frame_buffers& fb, pixel_rect tile, const shaded_triangle& t);
void raster_mapped(const frame_buffers& fb, pixel_rect tile, const mapped_triangle& t);
void raster_textured(const frame_buffers& fb, pixel_rect tile, const textured_triangle& t);
}  // namespace avx2
namespace generic {
void raster_shaded(const frame_buffers& fb, pixel_rect tile, const shaded_triangle& t);
void raster_mapped(const frame_buffers& fb, pixel_rect tile, const mapped_triangle& t);
void raster_textured(const frame_buffers& fb, pixel_rect tile, const textured_triangle& t);
}  // namespace generic

namespace {

simd_level detect() {
#if defined(__x86_64__) || defined(__i386__)
  // ROOMCAST_SIMD=generic forces the portable kernels (for comparisons).
  if (const char* forced = std::getenv("ROOMCAST_SIMD"); forced && std::strcmp(forced, "generic") == 0)
    return simd_level::generic;
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) return simd_level::avx2;
#endif
  return simd_level::generic;
}

simd_level& active() {
  static simd_level level = detect();
  return level;
}

}  // namespace

simd_level active_simd() {
  return active();
}

void force_simd(simd_level level) {
  if (level == simd_level::avx2 && detect_simd_support() != simd_level::avx2) return;
  active() = level;
}

simd_level detect_simd_support() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) return simd_level::avx2;
#endif
  return simd_level::generic;
}

void clear_tile(const frame_buffers& fb, pixel_rect tile, std::uint32_t background, float far_inv_w) {
  for (int y = tile.y0; y < tile.y1; ++y) {
    std::uint32_t* c = fb.color + std::size_t(y) * fb.stride;
    float* d = fb.depth + std::size_t(y) * fb.stride;
    std::fill(c + tile.x0, c + tile.x1, background);
    std::fill(d + tile.x0, d + tile.x1, far_inv_w);
    if (fb.ids) {
      std::uint32_t* i = fb.ids + std::size_t(y) * fb.stride;
      std::fill(i + tile.x0, i + tile.x1, 0u);
    }
  }
  if (fb.block_depth) {
    const int bx0 = tile.x0 / block_size, bx1 = (tile.x1 + block_size - 1) / block_size;
    for (int by = tile.y0 / block_size; by < (tile.y1 + block_size - 1) / block_size; ++by) {
      float* b = fb.block_depth + std::size_t(by) * fb.block_stride;
      std::fill(b + bx0, b + bx1, far_inv_w);
    }
  }
}

void raster_shaded(const frame_buffers& fb, pixel_rect tile, const shaded_triangle& t) {
  if (active() == simd_level::avx2)
    avx2::raster_shaded(fb, tile, t);
  else
    generic::raster_shaded(fb, tile, t);
}

void raster_mapped(const frame_buffers& fb, pixel_rect tile, const mapped_triangle& t) {
  if (active() == simd_level::avx2)
    avx2::raster_mapped(fb, tile, t);
  else
    generic::raster_mapped(fb, tile, t);
}

void raster_textured(const frame_buffers& fb, pixel_rect tile, const textured_triangle& t) {
  if (active() == simd_level::avx2)
    avx2::raster_textured(fb, tile, t);
  else
    generic::raster_textured(fb, tile, t);
}

}  // namespace roomcast::render::detail
