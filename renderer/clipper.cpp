#include "renderer/clipper.hpp"

#include <utility>

namespace roomcast::render::detail {
namespace {

// Signed distance to a plane: >= 0 inside.
float distance(const glm::vec4& p, std::uint32_t plane, const clip_bounds& b) {
  switch (plane) {
    case plane_near:
      return p.w - b.near_w;
    case plane_far:
      return b.far_w - p.w;
    case guard_left:
      return p.x + b.guard_x * p.w;
    case guard_right:
      return b.guard_x * p.w - p.x;
    case guard_bottom:
      return p.y + b.guard_y * p.w;
    case guard_top:
      return b.guard_y * p.w - p.y;
    default:
      return 0.0f;
  }
}

clip_vertex lerp(const clip_vertex& inside, const clip_vertex& outside, float t) {
  clip_vertex r;
  r.pos = inside.pos + (outside.pos - inside.pos) * t;
  for (std::size_t i = 0; i < r.attr.size(); ++i)
    r.attr[i] = inside.attr[i] + (outside.attr[i] - inside.attr[i]) * t;
  return r;
}

}  // namespace

std::uint32_t outcode(const glm::vec4& p, const clip_bounds& b) {
  std::uint32_t c = 0;
  // The near and guard tests fail for a coordinate that is not a number.
  if (!(p.w >= b.near_w)) c |= plane_near;
  if (p.w > b.far_w) c |= plane_far;
  if (p.x < -p.w) c |= plane_left;
  if (p.x > p.w) c |= plane_right;
  if (p.y < -p.w) c |= plane_bottom;
  if (p.y > p.w) c |= plane_top;
  if (!(p.x >= -b.guard_x * p.w)) c |= guard_left;
  if (!(p.x <= b.guard_x * p.w)) c |= guard_right;
  if (!(p.y >= -b.guard_y * p.w)) c |= guard_bottom;
  if (!(p.y <= b.guard_y * p.w)) c |= guard_top;
  return c;
}

int clip_triangle(const clip_vertex (&in)[3], std::uint32_t planes, const clip_bounds& b,
                  clip_vertex (&out)[max_clipped_vertices]) {
  clip_vertex buf_a[max_clipped_vertices], buf_b[max_clipped_vertices];
  clip_vertex* src = buf_a;
  clip_vertex* dst = buf_b;
  int n = 3;
  for (int i = 0; i < 3; ++i) src[i] = in[i];
  // Near first: after it every w is positive and the guard planes are sound.
  for (std::uint32_t plane : {plane_near, plane_far, guard_left, guard_right, guard_bottom, guard_top}) {
    if (!(planes & plane)) continue;
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const clip_vertex& p = src[i];
      const clip_vertex& q = src[(i + 1) % n];
      const float dp = distance(p.pos, plane, b), dq = distance(q.pos, plane, b);
      if (dp >= 0) dst[m++] = p;
      if ((dp >= 0) != (dq >= 0)) {
        // Always interpolate from the inside end: the same edge seen from
        // either of its triangles gives bit-identical results.
        if (dp >= 0)
          dst[m++] = lerp(p, q, dp / (dp - dq));
        else
          dst[m++] = lerp(q, p, dq / (dq - dp));
      }
    }
    n = m;
    std::swap(src, dst);
    if (n < 3) return 0;
  }
  for (int i = 0; i < n; ++i) out[i] = src[i];
  return n;
}

}  // namespace roomcast::render::detail
