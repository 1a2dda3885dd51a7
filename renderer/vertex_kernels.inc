// The vertex kernels, compiled once per instruction set: included by
// vertex_avx2.cpp and vertex_generic.cpp, each defining ROOMCAST_KERNEL_NS.
// Not a header: it defines functions.

#include <cmath>
#include <cstring>

#include "renderer/vertex_stage.hpp"

// Vectors pass by value between functions inlined into this file only.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace roomcast::render::detail::ROOMCAST_KERNEL_NS {
namespace {

using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));
constexpr int lanes = 8;

inline v8f splat(float f) {
  return v8f{} + f;
}
inline v8f max(v8f a, v8f b) {
  return a > b ? a : b;
}

// Eight lanes, one vertex each: clip position, light, outcode and snapping,
// the same operations in the same order as the scalar code of the header.
// One function of about a hundred lines from the loads to the stores: every
// value stays in vector registers, and the steps read in the order the
// scalar rules take them.
void eight(const vertex_job& j, std::size_t first, int count) {
  v8f px{}, py{}, pz{}, nx{}, ny{}, nz{};
  for (int i = 0; i < count; ++i) {
    const glm::vec3& p = j.positions[first + std::size_t(i)];
    const glm::vec3& n = j.normals[first + std::size_t(i)];
    px[i] = p.x;
    py[i] = p.y;
    pz[i] = p.z;
    nx[i] = n.x;
    ny[i] = n.y;
    nz[i] = n.z;
  }
  const float* m = j.mvp;
  const v8f cx = px * m[0] + py * m[4] + pz * m[8] + m[12];
  const v8f cy = px * m[1] + py * m[5] + pz * m[9] + m[13];
  const v8f cz = px * m[2] + py * m[6] + pz * m[10] + m[14];
  const v8f cw = px * m[3] + py * m[7] + pz * m[11] + m[15];
  const float* w = j.world;
  const v8f wx = px * w[0] + py * w[4] + pz * w[8] + w[12];
  const v8f wy = px * w[1] + py * w[5] + pz * w[9] + w[13];
  const v8f wz = px * w[2] + py * w[6] + pz * w[10] + w[14];
  const float* q = j.normal;
  v8f mx = nx * q[0] + ny * q[3] + nz * q[6];
  v8f my = nx * q[1] + ny * q[4] + nz * q[7];
  v8f mz = nx * q[2] + ny * q[5] + nz * q[8];
  const v8f len2 = mx * mx + my * my + mz * mz;
  v8f inv_len{};
  for (int i = 0; i < lanes; ++i) inv_len[i] = len2[i] > 0.0f ? 1.0f / std::sqrt(len2[i]) : 0.0f;
  mx *= inv_len;
  my *= inv_len;
  mz *= inv_len;

  const light_rig& rig = *j.rig;
  const std::size_t factor_stride = std::size_t(rig.point_count) + 1;
  float* factors = j.factors ? j.factors + first * factor_stride : nullptr;
  v8f fr = splat(rig.ambient.r), fg = splat(rig.ambient.g), fb = splat(rig.ambient.b);
  v8f br = fr, bg = fg, bb = fb;
  const v8f zero{};
  if (rig.has_sun) {
    const v8f d = mx * rig.sun_toward.x + my * rig.sun_toward.y + mz * rig.sun_toward.z;
    const v8f front = max(d, zero), back = max(-d, zero);
    fr += front * rig.sun_radiance.r;
    fg += front * rig.sun_radiance.g;
    fb += front * rig.sun_radiance.b;
    br += back * rig.sun_radiance.r;
    bg += back * rig.sun_radiance.g;
    bb += back * rig.sun_radiance.b;
    if (factors)
      for (int i = 0; i < count; ++i)
        factors[std::size_t(i) * factor_stride + std::size_t(rig.point_count)] = d[i];
  } else if (factors) {
    for (int i = 0; i < count; ++i)
      factors[std::size_t(i) * factor_stride + std::size_t(rig.point_count)] = 0.0f;
  }
  for (int l = 0; l < rig.point_count; ++l) {
    const v8f lx = rig.px[l] - wx, ly = rig.py[l] - wy, lz = rig.pz[l] - wz;
    const v8f d2 = lx * lx + ly * ly + lz * lz;
    const v8f ndotl = mx * lx + my * ly + mz * lz;
    v8f d{};
    for (int i = 0; i < lanes; ++i) d[i] = std::sqrt(d2[i]);
    // max(0, N.L) / max(d^2, 1e-4) with L = (Q - P) / d; a light exactly at
    // the vertex (d = 0) adds nothing.
    const v8f k = d > zero ? ndotl / d / max(d2, splat(1e-4f)) : zero;
    const v8f front = max(k, zero), back = max(-k, zero);
    fr += front * rig.pr[l];
    fg += front * rig.pg[l];
    fb += front * rig.pb[l];
    br += back * rig.pr[l];
    bg += back * rig.pg[l];
    bb += back * rig.pb[l];
    if (factors)
      for (int i = 0; i < count; ++i) factors[std::size_t(i) * factor_stride + std::size_t(l)] = k[i];
  }

  const clip_bounds& b = j.bounds;
  const v8i one = v8i{} + 1;
  // The near and guard tests are written so that a coordinate that is not a
  // number fails them: such a vertex goes to the clipper, which drops what it
  // cannot place.
  v8i code = ~(cw >= b.near_w) & (one << 0);
  code |= (cw > b.far_w) & (one << 1);
  code |= (cx < -cw) & (one << 2);
  code |= (cx > cw) & (one << 3);
  code |= (cy < -cw) & (one << 4);
  code |= (cy > cw) & (one << 5);
  code |= ~(cx >= -b.guard_x * cw) & (one << 8);
  code |= ~(cx <= b.guard_x * cw) & (one << 9);
  code |= ~(cy >= -b.guard_y * cw) & (one << 10);
  code |= ~(cy <= b.guard_y * cw) & (one << 11);

  // Snapping, for the vertices that need no clipping; the others get theirs
  // after clipping, and a division by a w near zero is never used.
  const v8f safe_w = (code & std::int32_t(plane_near)) ? splat(1.0f) : cw;
  const v8f iw = 1.0f / safe_w;
  constexpr float magic = 12582912.0f;
  const v8i guarded = code & std::int32_t(clipping_planes);
  const v8f fx = ((cx * iw * j.snap_x + j.snap_x) + magic) - magic;
  const v8f fy = ((j.snap_y - cy * iw * j.snap_y) + magic) - magic;
  const v8i sx = guarded ? v8i{} : __builtin_convertvector(guarded ? v8f{} : fx, v8i);
  const v8i sy = guarded ? v8i{} : __builtin_convertvector(guarded ? v8f{} : fy, v8i);

  for (int i = 0; i < count; ++i) {
    const std::size_t v = first + std::size_t(i);
    j.hot[v] = {sx[i], sy[i], iw[i], std::uint32_t(code[i])};
    vertex_cold& c = j.cold[v];
    c.clip = {cx[i], cy[i], cz[i], cw[i]};
    c.light[0] = fr[i];
    c.light[1] = fg[i];
    c.light[2] = fb[i];
    c.light[3] = br[i];
    c.light[4] = bg[i];
    c.light[5] = bb[i];
  }
}

}  // namespace

void transform_vertices(const vertex_job& job, std::size_t begin, std::size_t end) {
  for (std::size_t v = begin; v < end; v += lanes) eight(job, v, int(std::min<std::size_t>(lanes, end - v)));
}

}  // namespace roomcast::render::detail::ROOMCAST_KERNEL_NS
