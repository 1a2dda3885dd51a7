// The tile kernels, compiled once per instruction set: included by
// tile_raster_avx2.cpp and tile_raster_generic.cpp, each of which defines
// ROOMCAST_KERNEL_NS. Not a header: it defines functions.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "renderer/tile_raster.hpp"

// The eight-lane helpers below pass vectors by value between functions that
// are always inlined into one translation unit, so the ABI note GCC gives for
// 32-byte vectors without AVX does not concern anything outside this file.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace roomcast::render::detail::ROOMCAST_KERNEL_NS {
namespace {

// Eight lanes through GCC's vector extensions: AVX2 registers where the
// target has them, pairs of SSE registers otherwise, with the same code.
using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));

constexpr v8i lane_index = {0, 1, 2, 3, 4, 5, 6, 7};
constexpr v8f lane_offset = {0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f};

inline v8f load(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline v8i load(const std::uint32_t* p) {
  v8i v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, v8f v) {
  std::memcpy(p, &v, sizeof v);
}
inline void store(std::uint32_t* p, v8i v) {
  std::memcpy(p, &v, sizeof v);
}
inline v8f splat(float f) {
  return v8f{} + f;
}
inline v8i splat(std::int32_t i) {
  return v8i{} + i;
}

// round(255 c) per channel, packed as R | G << 8 | B << 16 | 0xff << 24.
inline v8i pack_rgb(v8f r, v8f g, v8f b) {
  const v8f lo = splat(0.0f), hi = splat(255.0f);
  auto channel = [&](v8f c) {
    v8f s = c * 255.0f + 0.5f;
    s = s < lo ? lo : s;
    s = s > hi ? hi : s;
    return __builtin_convertvector(s, v8i);
  };
  return channel(r) | (channel(g) << 8) | (channel(b) << 16) | splat(std::int32_t(0xff000000u));
}

// Whether any lane of a mask is set: one test instruction (two with SSE2)
// rather than eight lane extractions, which is what GCC makes of OR-ing the
// lanes. Only a branch depends on it, never a pixel.
inline bool any_lane(v8i m) {
#if defined(__AVX__)
  const __m256i v = __builtin_bit_cast(__m256i, m);
  return !_mm256_testz_si256(v, v);
#elif defined(__SSE2__)
  using v4i = std::int32_t __attribute__((vector_size(16)));
  v4i lo, hi;
  std::memcpy(&lo, &m, sizeof lo);
  std::memcpy(&hi, reinterpret_cast<const char*>(&m) + sizeof lo, sizeof hi);
  return _mm_movemask_epi8(__builtin_bit_cast(__m128i, lo | hi)) != 0;
#else
  return (m[0] | m[1] | m[2] | m[3] | m[4] | m[5] | m[6] | m[7]) != 0;
#endif
}

// floor(x) clamped to [0, n - 1], per lane: a texel index. x is first
// clamped to [-1, n], which changes no result and keeps the conversion in range.
inline v8i texel_index(v8f x, int n) {
  x = x < -1.0f ? splat(-1.0f) : x;
  x = x > float(n) ? splat(float(n)) : x;
  v8i i = __builtin_convertvector(x, v8i);   // toward zero
  i += __builtin_convertvector(i, v8f) > x;  // -1 where that rounded up
  i = i < 0 ? splat(0) : i;
  return i > n - 1 ? splat(n - 1) : i;
}

// The smallest of the eight lanes. __builtin_shufflevector (constant lane
// indices) is understood by both g++ (12 and later) and clang.
inline float hmin(v8f v) {
  v8f s = __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3);
  v = v < s ? v : s;
  s = __builtin_shufflevector(v, v, 2, 3, 0, 1, 6, 7, 4, 5);
  v = v < s ? v : s;
  s = __builtin_shufflevector(v, v, 1, 0, 3, 2, 5, 4, 7, 6);
  v = v < s ? v : s;
  return v[0];
}

// The three edge functions of a triangle, E(P) = A Px + B Py + C over
// sub-pixel coordinates, positive inside, and its pixel bounds in a tile.
//
// The top-left rule (as in the GL and D3D specifications): a pixel centre
// exactly on an edge belongs to the triangle only if the edge is a top edge
// (horizontal, the interior below it in y-down image coordinates) or a left
// edge (the interior to its right). Shared edges are then drawn exactly once.
// Non-top-left edges get a bias of -1, turning E >= 0 into E > 0 there.
struct edge_setup {
  std::int64_t a[3], b[3], c[3];
  int x0, y0, x1, y1;  // pixels to visit, inclusive-exclusive
  bool fits_int32;     // per-block stepping cannot overflow 32 bits
};

bool setup_edges(const std::int32_t* x, const std::int32_t* y, pixel_rect tile, edge_setup& e) {
  const std::int32_t min_x = std::min({x[0], x[1], x[2]}), max_x = std::max({x[0], x[1], x[2]});
  const std::int32_t min_y = std::min({y[0], y[1], y[2]}), max_y = std::max({y[0], y[1], y[2]});
  // Pixel p's centre is at p * 256 + 128: the first centre at or after min.
  const int half = subpixel_one / 2;
  auto first_pixel = [&](std::int32_t v) {
    return int((std::int64_t(v) - half + subpixel_one - 1) >> subpixel_bits);
  };
  auto last_pixel = [&](std::int32_t v) { return int((std::int64_t(v) - half) >> subpixel_bits); };
  e.x0 = std::max(tile.x0, first_pixel(min_x));
  e.y0 = std::max(tile.y0, first_pixel(min_y));
  e.x1 = std::min(tile.x1, last_pixel(max_x) + 1);
  e.y1 = std::min(tile.y1, last_pixel(max_y) + 1);
  if (e.x0 >= e.x1 || e.y0 >= e.y1) return false;
  std::int64_t span = 0;
  for (int k = 0; k < 3; ++k) {
    const int n = (k + 1) % 3;
    const std::int64_t dx = std::int64_t(x[n]) - x[k], dy = std::int64_t(y[n]) - y[k];
    const bool top_left = dy < 0 || (dy == 0 && dx > 0);
    e.a[k] = -dy;
    e.b[k] = dx;
    e.c[k] = dy * x[k] - dx * y[k] - (top_left ? 0 : 1);
    span = std::max(span, std::abs(dx) + std::abs(dy));
  }
  // Inside a block an edge that crosses it stays within 8 pixel steps of
  // zero: (|A| + |B|) * 256 * 16 must fit in 31 bits.
  e.fits_int32 = span < (std::int64_t(1) << 18);
  return true;
}

inline std::int64_t edge_at_pixel(const edge_setup& e, int k, int px, int py) {
  return e.a[k] * (std::int64_t(px) * subpixel_one + subpixel_one / 2) +
         e.b[k] * (std::int64_t(py) * subpixel_one + subpixel_one / 2) + e.c[k];
}

// Coverage of one 8x8 block, a lane mask (all ones or zero) per pixel row.
struct block_coverage {
  v8i rows[block_size];
};

enum class block_class { outside, partial, full };

// Classifies the block at (bx, by) against the edges and, when it is
// partial, computes its coverage. Whole blocks outside or inside an edge are
// decided from the edge's extreme corner without visiting pixels.
block_class cover_block(const edge_setup& e, int bx, int by, block_coverage& cov) {
  std::int64_t e0[3];
  bool crosses[3];
  bool any_cross = false;
  constexpr int last = block_size - 1;
  for (int k = 0; k < 3; ++k) {
    e0[k] = edge_at_pixel(e, k, bx, by);
    const std::int64_t sx = e.a[k] * subpixel_one, sy = e.b[k] * subpixel_one;
    const std::int64_t lo =
        e0[k] + std::min<std::int64_t>(0, sx) * last + std::min<std::int64_t>(0, sy) * last;
    const std::int64_t hi =
        e0[k] + std::max<std::int64_t>(0, sx) * last + std::max<std::int64_t>(0, sy) * last;
    if (hi < 0) return block_class::outside;
    crosses[k] = lo < 0;
    any_cross |= crosses[k];
  }
  if (!any_cross) return block_class::full;
  if (e.fits_int32) {
    v8i acc_row[3], step_y[3];
    for (int k = 0; k < 3; ++k) {
      if (crosses[k]) {
        acc_row[k] = splat(std::int32_t(e0[k])) + lane_index * std::int32_t(e.a[k] * subpixel_one);
        step_y[k] = splat(std::int32_t(e.b[k] * subpixel_one));
      } else {
        acc_row[k] = splat(0);
        step_y[k] = splat(0);
      }
    }
    for (int j = 0; j < block_size; ++j) {
      cov.rows[j] = (acc_row[0] | acc_row[1] | acc_row[2]) >= 0;
      for (int k = 0; k < 3; ++k) acc_row[k] += step_y[k];
    }
  } else {
    // Very long edges (thousands of pixels): exact 64-bit arithmetic, per pixel.
    for (int j = 0; j < block_size; ++j) {
      for (int i = 0; i < block_size; ++i) {
        bool in = true;
        for (int k = 0; k < 3; ++k)
          if (crosses[k]) in &= e0[k] + e.a[k] * subpixel_one * i + e.b[k] * subpixel_one * j >= 0;
        cov.rows[j][i] = in ? -1 : 0;
      }
    }
  }
  return block_class::partial;
}

// A value that varies linearly over the screen, evaluated at pixel centres
// relative to an origin pixel near the triangle (so floats keep their
// precision far from the screen's corner): v = at + dx (px - ox) + dy (py - oy).
struct plane {
  float at, dx, dy;
};

// The plane through three vertex values, from the snapped positions (in
// double: the differences of large coordinates must not lose bits).
struct plane_builder {
  double x0, y0, x10, y10, x20, y20, inv_det;

  plane_builder(const std::int32_t* x, const std::int32_t* y) {
    const double s = 1.0 / subpixel_one;
    x0 = x[0] * s;
    y0 = y[0] * s;
    x10 = (x[1] - x[0]) * s;
    y10 = (y[1] - y[0]) * s;
    x20 = (x[2] - x[0]) * s;
    y20 = (y[2] - y[0]) * s;
    inv_det = 1.0 / (x10 * y20 - x20 * y10);
  }
  plane make(const float* v, int ox, int oy) const {
    const double v10 = double(v[1]) - v[0], v20 = double(v[2]) - v[0];
    const double dx = (v10 * y20 - v20 * y10) * inv_det;
    const double dy = (v20 * x10 - v10 * x20) * inv_det;
    // Pixel (px, py)'s centre is (px + 0.5, py + 0.5).
    const double at = v[0] + dx * (ox + 0.5 - x0) + dy * (oy + 0.5 - y0);
    return {float(at), float(dx), float(dy)};
  }
};

// A bound on the 1/w any pixel of the triangle can get: its vertices' largest,
// plus a margin for the rounding of the plane evaluation (a few units in the
// last place of values of that size; 2^-16 relative is far more).
inline float nearest_inv_w(const float* inv_w) {
  return std::max({inv_w[0], inv_w[1], inv_w[2]}) * (1.0f + 1.0f / 65536.0f);
}

// Walks the blocks of a triangle's bounds in a tile, handing each covered
// block and its coverage to `shade`. Blocks whose coarse depth is already as
// near as `nearest` (see frame_buffers::block_depth) are hidden and skipped.
template <class Shade>
void walk_blocks(const frame_buffers& fb, const edge_setup& e, float nearest, Shade&& shade) {
  const int bx0 = e.x0 & ~(block_size - 1), by0 = e.y0 & ~(block_size - 1);
  block_coverage cov;
  for (int by = by0; by < e.y1; by += block_size) {
    const float* coarse =
        fb.block_depth ? fb.block_depth + std::size_t(by / block_size) * fb.block_stride : nullptr;
    for (int bx = bx0; bx < e.x1; bx += block_size) {
      if (coarse && !(nearest > coarse[bx / block_size])) continue;
      const block_class c = cover_block(e, bx, by, cov);
      if (c == block_class::outside) continue;
      shade(bx, by, c == block_class::full, cov);
    }
  }
}

}  // namespace

// Kept whole (about ninety lines): the planes and the row values live in the
// block lambda, which the compiler keeps in vector registers across the block
// walk; split into functions, they would go through memory for every block.
void raster_shaded(const frame_buffers& fb, pixel_rect tile, const shaded_triangle& t) {
  edge_setup e;
  if (!setup_edges(t.x, t.y, tile, e)) return;
  const v8i id = splat(std::int32_t(t.id));
  const v8f ones = splat(1.0f);
  const int ox = e.x0, oy = e.y0;
  // The planes are built at the first block that is not outside: most small
  // triangles' bounds in a tile hold no covered block at all.
  bool have_planes = false;
  plane p_iw{}, p_r{}, p_g{}, p_b{};
  auto build_planes = [&] {
    const plane_builder pb(t.x, t.y);
    // Perspective-correct colour: c/w and 1/w are linear on the screen.
    float rw[3], gw[3], bw[3];
    for (int k = 0; k < 3; ++k) {
      rw[k] = t.r[k] * t.inv_w[k];
      gw[k] = t.g[k] * t.inv_w[k];
      bw[k] = t.b[k] * t.inv_w[k];
    }
    p_iw = pb.make(t.inv_w, ox, oy);
    p_r = pb.make(rw, ox, oy);
    p_g = pb.make(gw, ox, oy);
    p_b = pb.make(bw, ox, oy);
    have_planes = true;
  };

  walk_blocks(fb, e, nearest_inv_w(t.inv_w), [&](int bx, int by, bool full, const block_coverage& cov) {
    if (!have_planes) build_planes();
    const v8f fx = lane_offset + float(bx - ox);
    const float fy = float(by - oy);
    v8f iw_row = splat(p_iw.at + p_iw.dy * fy) + fx * p_iw.dx;
    v8f r_row = splat(p_r.at + p_r.dy * fy) + fx * p_r.dx;
    v8f g_row = splat(p_g.at + p_g.dy * fy) + fx * p_g.dx;
    v8f b_row = splat(p_b.at + p_b.dy * fy) + fx * p_b.dx;
    // The farthest depth in the block once it is drawn: its new coarse depth.
    v8f farthest = splat(std::numeric_limits<float>::infinity());
    auto fold_row = [&](int j) {
      const v8f d = load(fb.depth + std::size_t(by + j) * fb.stride + bx);
      farthest = farthest < d ? farthest : d;
    };
    // Rows outside the triangle's bounds hold no covered pixel (a small
    // triangle has one or two of eight): only their depth is read, and the
    // rows above are stepped over by the same additions, so the planes'
    // values, and the pixels, do not change.
    const int j0 = std::max(0, e.y0 - by), j1 = std::min(block_size, e.y1 - by);
    for (int j = 0; j < j0; ++j) {
      fold_row(j);
      iw_row += p_iw.dy;
      r_row += p_r.dy;
      g_row += p_g.dy;
      b_row += p_b.dy;
    }
    for (int j = j1; j < block_size; ++j) fold_row(j);
    for (int j = j0; j < j1; ++j) {
      const std::size_t offset = std::size_t(by + j) * fb.stride + bx;
      float* depth = fb.depth + offset;
      std::uint32_t* color = fb.color + offset;
      const v8f old_depth = load(depth);
      v8i pass = iw_row > old_depth;
      if (!full) pass &= cov.rows[j];
      if (!any_lane(pass)) {
        farthest = farthest < old_depth ? farthest : old_depth;
        iw_row += p_iw.dy;
        r_row += p_r.dy;
        g_row += p_g.dy;
        b_row += p_b.dy;
        continue;
      }
      const v8f w = ones / iw_row;
      const v8i rgb = pack_rgb(r_row * w, g_row * w, b_row * w);
      const v8f new_depth = pass ? iw_row : old_depth;
      farthest = farthest < new_depth ? farthest : new_depth;
      store(depth, new_depth);
      store(color, pass ? rgb : load(color));
      if (fb.ids) {
        std::uint32_t* ids = fb.ids + offset;
        store(ids, pass ? id : load(ids));
      }
      iw_row += p_iw.dy;
      r_row += p_r.dy;
      g_row += p_g.dy;
      b_row += p_b.dy;
    }
    if (fb.block_depth)
      fb.block_depth[std::size_t(by / block_size) * fb.block_stride + bx / block_size] = hmin(farthest);
  });
}

// Kept whole, as raster_shaded, for the same reason.
void raster_textured(const frame_buffers& fb, pixel_rect tile, const textured_triangle& t) {
  edge_setup e;
  if (!setup_edges(t.x, t.y, tile, e)) return;
  const plane_builder pb(t.x, t.y);
  float uw[3], vw[3];
  for (int k = 0; k < 3; ++k) {
    uw[k] = t.u[k] * t.inv_w[k];
    vw[k] = t.v[k] * t.inv_w[k];
  }
  const int ox = e.x0, oy = e.y0;
  const plane p_iw = pb.make(t.inv_w, ox, oy), p_u = pb.make(uw, ox, oy), p_v = pb.make(vw, ox, oy);
  const image& tex = *t.texture;
  const int tw = tex.width, th = tex.height;
  // A row of eight pixels at a time, with the scalar rules' exact operations
  // per lane (the same order, no contraction), so the pixels are those of a
  // per-pixel loop.
  const v8f fx0 = lane_offset;
  const float light[3] = {t.light[0], t.light[1], t.light[2]};
  walk_blocks(fb, e, nearest_inv_w(t.inv_w), [&](int bx, int by, bool full, const block_coverage& cov) {
    const v8f fx = fx0 + float(bx - ox);
    for (int j = 0; j < block_size; ++j) {
      v8i pass = full ? splat(-1) : cov.rows[j];
      if (!any_lane(pass)) continue;
      const std::size_t offset = std::size_t(by + j) * fb.stride + bx;
      float* depth = fb.depth + offset;
      std::uint32_t* color = fb.color + offset;
      const float fy = float(by + j - oy);
      const v8f iw = p_iw.at + p_iw.dx * fx + p_iw.dy * fy;
      const v8f old_depth = load(depth);
      pass &= iw > old_depth;
      if (!any_lane(pass)) continue;
      // Lanes that fail keep w = 1, so nothing below overflows there.
      const v8f w = splat(1.0f) / (pass ? iw : splat(1.0f));
      const v8f u = (p_u.at + p_u.dx * fx + p_u.dy * fy) * w;
      const v8f v = (p_v.at + p_v.dx * fx + p_v.dy * fy) * w;
      const v8i tx = texel_index(u * float(tw), tw), ty = texel_index(v * float(th), th);
      v8i texel;
      for (int i = 0; i < 8; ++i) {
        std::uint32_t value;
        std::memcpy(&value, tex.rgba.data() + (std::size_t(ty[i]) * std::size_t(tw) + std::size_t(tx[i])) * 4,
                    sizeof value);
        texel[i] = std::int32_t(value);
      }
      pass &= ((texel >> 24) & 0xff) >= 128;  // alpha < 0.5 is cut out
      if (!any_lane(pass)) continue;
      auto channel = [&](int k) {
        v8f c = __builtin_convertvector((texel >> (8 * k)) & 0xff, v8f) * light[k] + 0.5f;
        c = c < 0.0f ? splat(0.0f) : c;
        c = c > 255.0f ? splat(255.0f) : c;
        return __builtin_convertvector(c, v8i);
      };
      const v8i rgb = channel(0) | (channel(1) << 8) | (channel(2) << 16) | splat(std::int32_t(0xff000000u));
      store(depth, pass ? iw : old_depth);
      store(color, pass ? rgb : load(color));
      if (fb.ids) {
        std::uint32_t* ids = fb.ids + offset;
        store(ids, pass ? splat(std::int32_t(t.id)) : load(ids));
      }
    }
  });
}

#include "renderer/tile_raster_mapped.inc"

}  // namespace roomcast::render::detail::ROOMCAST_KERNEL_NS
