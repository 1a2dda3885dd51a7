#include "renderer/shadow_pass.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>

#include "renderer/tile_raster.hpp"

namespace roomcast::render::detail {
namespace {

using surface = shadow_surface;

// Light i's factor at a point with unit normal n (zero: none), the same
// operations as the vertex kernels.
float point_factor(const point_light& l, const glm::vec3& p, const glm::vec3& n) {
  const float lx = l.position.x - p.x, ly = l.position.y - p.y, lz = l.position.z - p.z;
  const float d2 = lx * lx + ly * ly + lz * lz;
  const float ndotl = n.x * lx + n.y * ly + n.z * lz;
  const float d = std::sqrt(d2);
  return d > 0.0f ? ndotl / d / std::max(d2, 1e-4f) : 0.0f;
}

void set_up(surface& f, std::uint64_t frame, std::uint32_t ref, const scene& s, const shadow_maps& maps,
            std::span<const shadow_chunk> chunks, const glm::vec3& eye, const glm::vec3& sun_toward, bool sun,
            bool classified) {
  const shadow_chunk& c = chunks[(ref & ~shadow_ref_bits) >> shadow_ref_local_bits];
  const std::uint32_t t = c.first_triangle + (ref & ((1u << shadow_ref_local_bits) - 1));
  const mesh& m = *c.model->mesh;
  glm::vec3 p[3], n[3];
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t v = m.indices[std::size_t(t) * 3 + std::size_t(k)];
    p[k] = glm::vec3(c.world * glm::vec4(m.positions[v], 1.0f));
    const glm::vec3 wn = c.normal * m.normals[v];
    const float len2 = glm::dot(wn, wn);
    n[k] = len2 > 0.0f ? wn * (1.0f / std::sqrt(len2)) : glm::vec3(0.0f);
  }
  f.ref = ref;
  f.frame = frame;
  f.id = c.model->id;
  f.p0 = p[0];
  f.e1 = p[1] - p[0];
  f.e2 = p[2] - p[0];
  const glm::vec3 g = glm::cross(f.e1, f.e2);
  const float glen = glm::length(g);
  f.n = glen > 0.0f ? g / glen : glm::vec3(0.0f);
  f.d00 = glm::dot(f.e1, f.e1);
  f.d01 = glm::dot(f.e1, f.e2);
  f.d11 = glm::dot(f.e2, f.e2);
  const float den = f.d00 * f.d11 - f.d01 * f.d01;
  f.inv_den = den != 0.0f ? 1.0f / den : 0.0f;
  // Counter-clockwise seen from the eye is the front (docs/rendering.md).
  const float side = glm::dot(g, eye - p[0]) >= 0.0f ? 1.0f : -1.0f;
  const glm::vec3 base = c.model->color * m.materials[m.triangle_material[t]];
  for (glm::vec3& v : f.sure) v = s.ambient * base;
  f.partly.clear();
  // Another scene's maps (see maps_for_frame) show the shadows as they were:
  // their classification holds where the model still has its mesh and the
  // lights are as many. Without `classified` every light is looked up.
  const shadow_maps::coverage* cover =
      classified && maps.light_count() == s.lights.size() ? maps.coverage_of(c.model_index, &m, t) : nullptr;
  const std::size_t lights = s.lights.size() + (sun ? 1 : 0);
  for (std::size_t i = 0; i < lights; ++i) {
    if (cover && cover[i] == shadow_maps::coverage::shadowed) continue;
    const bool is_point = i < s.lights.size();
    float k[3];
    bool any = false;
    for (int j = 0; j < 3; ++j) {
      const float raw = is_point ? point_factor(s.lights[i], p[j], n[j]) : glm::dot(n[j], sun_toward);
      k[j] = std::max(0.0f, side * raw);
      any = any || k[j] > 0.0f;
    }
    if (!any) continue;
    const glm::vec3 color =
        base * (is_point ? s.lights[i].color * s.lights[i].power : s.sun->color * s.sun->power);
    if (cover && cover[i] == shadow_maps::coverage::lit) {
      for (int j = 0; j < 3; ++j) f.sure[j] += color * k[j];
      continue;
    }
    // The light lies on one side of the triangle's plane for all of it.
    const float toward = is_point ? glm::dot(f.n, s.lights[i].position - p[0]) : glm::dot(f.n, sun_toward);
    f.partly.push_back({i, color, toward >= 0.0f ? f.n : -f.n, {k[0], k[1], k[2]}});
  }
}

// The surfaces set up lately on this thread, by ref: the rows of a task
// meet the same triangles again, and set-up costs more than a pixel. An
// entry belongs to one frame (its number), so frames never share one.
struct surface_cache {
  static constexpr std::size_t slots = 1024;
  std::vector<surface> entries{slots};
};

std::uint32_t channel(float lit, std::uint32_t texel) {
  return std::uint32_t(std::clamp(lit, 0.0f, 1.0f) * float(texel) + 0.5f);
}

}  // namespace

namespace avx2 {
void shade_lanes(const shadow_surface& f, const shadow_maps& maps, std::size_t point_count,
                 const pixel_rays& rays, const frame_buffers& fb, int y, int x);
}  // namespace avx2
namespace generic {
void shade_lanes(const shadow_surface& f, const shadow_maps& maps, std::size_t point_count,
                 const pixel_rays& rays, const frame_buffers& fb, int y, int x);
}  // namespace generic

void shade_lanes(const shadow_surface& f, const shadow_maps& maps, std::size_t point_count,
                 const pixel_rays& rays, const frame_buffers& fb, int y, int x) {
  if (active_simd() == simd_level::avx2)
    avx2::shade_lanes(f, maps, point_count, rays, fb, y, x);
  else
    generic::shade_lanes(f, maps, point_count, rays, fb, y, x);
}

void shade_shadowed_rows(const scene& s, const shadow_maps& maps, std::span<const shadow_chunk> chunks,
                         const pixel_rays& rays, const frame_buffers& fb, std::uint64_t frame, int row0,
                         int row1, bool shortcuts) {
  const bool sun = s.sun && s.sun->power > 0.0f && glm::length(s.sun->direction) > 0.0f;
  const glm::vec3 sun_toward = sun ? -glm::normalize(s.sun->direction) : glm::vec3(0.0f);
  const std::size_t point_count = s.lights.size();
  thread_local surface_cache cache;
  const surface* last = nullptr;
  for (int y = row0; y < row1; ++y) {
    std::uint32_t* ids = fb.ids + std::size_t(y) * std::size_t(fb.stride);
    std::uint32_t* color = fb.color + std::size_t(y) * std::size_t(fb.stride);
    const glm::vec3 row_ray = rays.ray00 + float(y) * rays.ray_dy;
    for (int x = 0; x < fb.width; ++x) {
      const std::uint32_t ref = ids[x];
      if ((ref & shadow_ref_bits) != shadow_ref_bits) continue;
      if (!last || last->ref != ref) {
        surface& e = cache.entries[(ref * 2654435761u >> 16) & (surface_cache::slots - 1)];
        if (e.ref != ref || e.frame != frame)
          set_up(e, frame, ref, s, maps, chunks, rays.eye, sun_toward, sun, shortcuts);
        last = &e;
      }
      const surface& f = *last;
      if (shortcuts) {
        // The pixels of this surface in this group of eight and the whole
        // groups after it; the others of the group stay for the next step.
        shade_lanes(f, maps, point_count, rays, fb, y, x & ~7);
        continue;
      }
      // The point the pixel centre's eye ray meets the triangle's plane, and
      // its barycentric coordinates there (perspective-correct by construction).
      const glm::vec3 dir = row_ray + float(x) * rays.ray_dx;
      const float denom = glm::dot(f.n, dir);
      const float t = denom != 0.0f ? glm::dot(f.n, f.p0 - rays.eye) / denom : 0.0f;
      const glm::vec3 p = rays.eye + t * dir;
      const glm::vec3 v = p - f.p0;
      const float d20 = glm::dot(v, f.e1), d21 = glm::dot(v, f.e2);
      const float b1 = (f.d11 * d20 - f.d01 * d21) * f.inv_den;
      const float b2 = (f.d00 * d21 - f.d01 * d20) * f.inv_den;
      const float b0 = 1.0f - b1 - b2;
      glm::vec3 lit = b0 * f.sure[0] + b1 * f.sure[1] + b2 * f.sure[2];
      for (const surface::partial& l : f.partly) {
        const float term = b0 * l.k[0] + b1 * l.k[1] + b2 * l.k[2];
        if (!(term > 0.0f)) continue;
        if (l.light < point_count ? maps.sees_light(l.light, p, l.normal) : maps.sees_sun(p, l.normal))
          lit += l.color * term;
      }
      const std::uint32_t texel = color[x];
      color[x] = channel(lit.r, texel & 0xff) | channel(lit.g, (texel >> 8) & 0xff) << 8 |
                 channel(lit.b, (texel >> 16) & 0xff) << 16 | 0xff000000u;
      ids[x] = f.id;
    }
  }
}

}  // namespace roomcast::render::detail
