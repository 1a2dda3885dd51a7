// The shading pass's lanes, compiled once per instruction set: included by
// shadow_pass_avx2.cpp and shadow_pass_generic.cpp, each defining
// ROOMCAST_KERNEL_NS. Not a header: it defines functions.
//
// Eight pixels of one surface go through the very operations, in the very
// order, that shade_shadowed_rows and shadow_maps::sees_light /sees_sun take
// for one (no contraction into FMA), so a pixel does not depend on whether
// it was shaded alone or in lanes.

#include <cmath>
#include <cstring>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "renderer/shadow_pass.hpp"

// Vectors pass by value between functions inlined into this file only.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace roomcast::render::detail::ROOMCAST_KERNEL_NS {
namespace {

using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));
constexpr int lanes = 8;
constexpr v8f lane_offset = {0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f};
constexpr v8i lane_index = {0, 1, 2, 3, 4, 5, 6, 7};

[[gnu::always_inline]] inline v8f splat(float f) {
  return v8f{} + f;
}
[[gnu::always_inline]] inline v8i splat(std::int32_t i) {
  return v8i{} + i;
}
[[gnu::always_inline]] inline v8f vsqrt(v8f v) {
#if defined(__AVX__)
  return __builtin_ia32_sqrtps256(v);
#else
  for (int i = 0; i < lanes; ++i) v[i] = std::sqrt(v[i]);
  return v;
#endif
}
[[gnu::always_inline]] inline v8f vabs(v8f v) {
  return v < 0.0f ? -v : v;
}
[[gnu::always_inline]] inline v8f vmin(v8f a, v8f b) {
  return a < b ? a : b;
}
[[gnu::always_inline]] inline v8f vmax(v8f a, v8f b) {
  return a > b ? a : b;
}
[[gnu::always_inline]] inline v8i vclamp(v8i v, std::int32_t lo, std::int32_t hi) {
  v = v < lo ? splat(lo) : v;
  return v > hi ? splat(hi) : v;
}
// Lane i of the result is base[index[i]] where `use` is set, else 0.
[[gnu::always_inline]] inline v8f gather(const float* base, v8i index, v8i use) {
#if defined(__AVX2__)
  const __m256 zero = _mm256_setzero_ps();
  return __builtin_bit_cast(v8f, _mm256_mask_i32gather_ps(zero, base, __builtin_bit_cast(__m256i, index),
                                                          __builtin_bit_cast(__m256, use), 4));
#else
  v8f out{};
  for (int i = 0; i < lanes; ++i)
    if (use[i]) out[i] = base[index[i]];
  return out;
#endif
}

[[gnu::always_inline]] inline bool any_lane(v8i m) {
  std::int32_t any = 0;
  for (int i = 0; i < lanes; ++i) any |= m[i];
  return any != 0;
}

[[gnu::always_inline]] inline bool all_lanes(v8i m) {
  std::int32_t all = -1;
  for (int i = 0; i < lanes; ++i) all &= m[i];
  return all != 0;
}

// shadow_rules::bias_for, per lane.
[[gnu::always_inline]] inline v8f bias_for(v8f texel_world, v8f cos_theta) {
  v8f c = cos_theta < 0.1f ? splat(0.1f) : cos_theta;
  c = c > 1.0f ? splat(1.0f) : c;
  return shadow_rules::self_distance + texel_world * vsqrt(1.0f - c * c) / c;
}

struct lanes3 {
  v8f x, y, z;
};

// shadow_maps::sees_light, per lane: all-ones where the point sees the light.
[[gnu::always_inline]] inline v8i sees_light(const shadow_maps::cube& c, const lanes3& p,
                                             const glm::vec3& normal) {
  using shadow_rules::self_distance;
  const v8f tx = c.position.x - p.x, ty = c.position.y - p.y, tz = c.position.z - p.z;
  const v8f dist = vsqrt(tx * tx + ty * ty + tz * tz);
  const v8i far_enough = dist > self_distance;
  const v8f safe_dist = far_enough ? dist : splat(1.0f);
  const v8f cos_theta = (normal.x * tx + normal.y * ty + normal.z * tz) / safe_dist;
  const v8f offset = shadow_rules::normal_offset * 2.0f * dist / float(c.size);
  const v8f vx = (p.x + normal.x * offset) - c.position.x;
  const v8f vy = (p.y + normal.y * offset) - c.position.y;
  const v8f vz = (p.z + normal.z * offset) - c.position.z;
  const v8f ax = vabs(vx), ay = vabs(vy), az = vabs(vz);
  const v8i is_x = (ax >= ay) & (ax >= az);
  const v8i is_y = ~is_x & (ay >= az);
  const v8f z = is_x ? ax : (is_y ? ay : az);
  const v8f major = is_x ? vx : (is_y ? vy : vz);
  const v8f s = is_x ? vy : (is_y ? vz : vx);
  const v8f t = is_x ? vz : (is_y ? vx : vy);
  const v8i in_front = z > self_distance;
  const v8f safe_z = in_front ? z : splat(1.0f);
  const v8f inv_z = 1.0f / safe_z;
  const v8i axis = is_x ? splat(0) : (is_y ? splat(1) : splat(2));
  const v8i face = axis * 2 + (major < 0.0f ? splat(1) : splat(0));
  const float half = 0.5f * float(c.size);
  const v8i ix = vclamp(__builtin_convertvector((s * inv_z + 1.0f) * half, v8i), 0, c.size - 1);
  const v8i iy = vclamp(__builtin_convertvector((t * inv_z + 1.0f) * half, v8i), 0, c.size - 1);
  const v8i index = iy * c.size + ix;
  const v8i look = far_enough & in_front;
  // Each face is a grid of its own: a gather per face the lanes look into
  // (mostly one).
  v8f stored{};
  for (int f = 0; f < 6; ++f) {
    const v8i here = look & (face == f);
    if (any_lane(here)) stored = here ? gather(c.faces[std::size_t(f)]->depth.data(), index, here) : stored;
  }
  const v8f r = vsqrt(vx * vx + vy * vy + vz * vz);
  const v8f safe_r = r > 0.0f ? r : splat(1.0f);
  const v8f texel_world = (2.0f / float(c.size)) * r * r * inv_z;
  return ~look | (stored >= z - bias_for(texel_world, cos_theta) * (z / safe_r));
}

// shadow_maps::sees_sun, per lane.
[[gnu::always_inline]] inline v8i sees_sun(const shadow_maps::sun_map& m, const lanes3& p,
                                           const glm::vec3& normal) {
  const float cos_theta = -(normal.x * m.travel.x + normal.y * m.travel.y + normal.z * m.travel.z);
  const float offset = shadow_rules::normal_offset * m.texel;
  const v8f qx = p.x + normal.x * offset, qy = p.y + normal.y * offset, qz = p.z + normal.z * offset;
  const v8f fx = (m.u_axis.x * qx + m.u_axis.y * qy + m.u_axis.z * qz - m.u0) / m.texel;
  const v8f fy = (m.v_axis.x * qx + m.v_axis.y * qy + m.v_axis.z * qz - m.v0) / m.texel;
  const float size = float(m.size);
  const v8i inside = (fx >= 0.0f) & (fy >= 0.0f) & (fx < size) & (fy < size);
  const v8i ix = inside ? __builtin_convertvector(fx, v8i) : splat(0);
  const v8i iy = inside ? __builtin_convertvector(fy, v8i) : splat(0);
  // A gather per band of rows the lanes look into (mostly one).
  const v8i band = iy / shadow_maps::sun_map::band_rows;
  const v8i index = (iy - band * shadow_maps::sun_map::band_rows) * m.size + ix;
  v8f stored{};
  for (std::size_t b = 0; b < m.band_view.size(); ++b) {
    const v8i here = inside & (band == std::int32_t(b));
    if (any_lane(here)) stored = here ? gather(m.band_view[b]->depth.data(), index, here) : stored;
  }
  const v8f depth = m.travel.x * qx + m.travel.y * qy + m.travel.z * qz - m.d0;
  return ~inside | (stored >= depth - shadow_rules::bias_for(m.texel, cos_theta));
}

// round(clamp(lit) x texel) per lane, for one channel of 0..255 texels.
[[gnu::always_inline]] inline v8i channel(v8f lit, v8i texel) {
  lit = vmin(vmax(lit, splat(0.0f)), splat(1.0f));
  return __builtin_convertvector(lit * __builtin_convertvector(texel, v8f) + 0.5f, v8i);
}

}  // namespace

void shade_lanes(const shadow_surface& f, const shadow_maps& maps, std::size_t point_count,
                 const pixel_rays& rays, const frame_buffers& fb, int y, int x) {
  const glm::vec3 row_ray = rays.ray00 + float(y) * rays.ray_dy;
  const float plane =
      f.n.x * (f.p0.x - rays.eye.x) + f.n.y * (f.p0.y - rays.eye.y) + f.n.z * (f.p0.z - rays.eye.z);
  const v8i id = splat(std::int32_t(f.id));
  // The stride is a whole number of groups, so a group never leaves its row;
  // pixels past the width are not the frame's.
  for (; x < fb.width; x += lanes) {
    const std::size_t offset = std::size_t(y) * std::size_t(fb.stride) + std::size_t(x);
    v8i ids;
    std::memcpy(&ids, fb.ids + offset, sizeof ids);
    const v8i mine = (ids == splat(std::int32_t(f.ref))) & ((lane_index + x) < fb.width);
    if (!any_lane(mine)) return;
    // The points the pixel centres' eye rays meet the triangle's plane, and
    // their barycentric coordinates there.
    const v8f px = lane_offset + float(x);
    const v8f dx = row_ray.x + px * rays.ray_dx.x, dy = row_ray.y + px * rays.ray_dx.y,
              dz = row_ray.z + px * rays.ray_dx.z;
    const v8f denom = f.n.x * dx + f.n.y * dy + f.n.z * dz;
    const v8i hits = denom != 0.0f;
    const v8f t = hits ? plane / (hits ? denom : splat(1.0f)) : splat(0.0f);
    const lanes3 p{rays.eye.x + t * dx, rays.eye.y + t * dy, rays.eye.z + t * dz};
    const v8f vx = p.x - f.p0.x, vy = p.y - f.p0.y, vz = p.z - f.p0.z;
    const v8f d20 = vx * f.e1.x + vy * f.e1.y + vz * f.e1.z;
    const v8f d21 = vx * f.e2.x + vy * f.e2.y + vz * f.e2.z;
    const v8f b1 = (f.d11 * d20 - f.d01 * d21) * f.inv_den;
    const v8f b2 = (f.d00 * d21 - f.d01 * d20) * f.inv_den;
    const v8f b0 = 1.0f - b1 - b2;
    v8f r = b0 * f.sure[0].r + b1 * f.sure[1].r + b2 * f.sure[2].r;
    v8f gr = b0 * f.sure[0].g + b1 * f.sure[1].g + b2 * f.sure[2].g;
    v8f b = b0 * f.sure[0].b + b1 * f.sure[1].b + b2 * f.sure[2].b;
    for (const shadow_surface::partial& l : f.partly) {
      const v8f term = b0 * l.k[0] + b1 * l.k[1] + b2 * l.k[2];
      const v8i reaches = term > 0.0f;
      if (!any_lane(reaches)) continue;
      // Another scene's maps (see maps_for_frame) may have fewer lights.
      v8i seen = reaches;
      if (l.light >= point_count)
        seen &= sees_sun(maps.sun(), p, l.normal);
      else if (l.light < maps.light_count())
        seen &= sees_light(maps.cube_of(l.light), p, l.normal);
      r += seen ? l.color.r * term : splat(0.0f);
      gr += seen ? l.color.g * term : splat(0.0f);
      b += seen ? l.color.b * term : splat(0.0f);
    }
    v8i texel;
    std::memcpy(&texel, fb.color + offset, sizeof texel);
    const v8i out = channel(r, texel & 0xff) | channel(gr, (texel >> 8) & 0xff) << 8 |
                    channel(b, (texel >> 16) & 0xff) << 16 | splat(std::int32_t(0xff000000u));
    const v8i was = texel;
    const v8i kept = mine ? out : was;
    std::memcpy(fb.color + offset, &kept, sizeof kept);
    const v8i new_ids = mine ? id : ids;
    std::memcpy(fb.ids + offset, &new_ids, sizeof new_ids);
    if (!all_lanes(mine)) return;
  }
}

}  // namespace roomcast::render::detail::ROOMCAST_KERNEL_NS
