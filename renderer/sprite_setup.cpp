#include "renderer/sprite_setup.hpp"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "renderer/transform.hpp"

namespace roomcast::render::detail {
namespace {

// The unit vector a sprite faces: a billboard turns about +Y toward the eye
// (seen from straight above, away from the view direction), another one
// faces its yaw.
glm::vec3 sprite_facing(const sprite_instance& sp, const camera& cam) {
  if (!sp.billboard) {
    const float yaw = glm::radians(sp.yaw);
    return glm::vec3(std::sin(yaw), 0.0f, std::cos(yaw));
  }
  glm::vec3 facing(cam.position.x - sp.position.x, 0.0f, cam.position.z - sp.position.z);
  if (glm::dot(facing, facing) < 1e-12f) {
    const glm::dvec3 f = camera_forward(cam);
    facing = -glm::vec3(float(f.x), 0.0f, float(f.z));
  }
  if (glm::dot(facing, facing) < 1e-12f) facing = glm::vec3(0, 0, 1);
  return glm::normalize(facing);
}

// A sprite's quad in the world and the one light colour it is drawn with.
struct sprite_quad {
  // Bottom-left, bottom-right, top-right, top-left.
  glm::vec3 corner[4];
  glm::vec3 light;
};

sprite_quad make_sprite_quad(const sprite_instance& sp, const camera& cam, const light_rig& rig) {
  const glm::vec3 facing = sprite_facing(sp, cam);
  const glm::vec3 right = glm::normalize(glm::cross(glm::vec3(0, 1, 0), facing));
  const glm::vec3 half_w = right * (sp.size.x * 0.5f);
  const glm::vec3 up(0.0f, sp.size.y, 0.0f);
  const glm::vec3 bottom_left = sp.position - half_w, bottom_right = sp.position + half_w;
  sprite_quad q{{bottom_left, bottom_right, bottom_right + up, bottom_left + up}, glm::vec3(0.0f)};
  // The sprite's light: evaluated at its centre, the normal toward the camera, C = 1.
  const glm::vec3 centre = sp.position + up * 0.5f;
  glm::vec3 n = cam.position - centre;
  n = glm::dot(n, n) > 0.0f ? glm::normalize(n) : facing;
  q.light = glm::clamp(light_vertex(rig, centre, n).front, 0.0f, 1.0f);
  return q;
}

// Sets up one triangle of a sprite from snapped vertices (attr[k]: u, v) and
// bins it; a sprite is seen from both sides.
void emit_sprite_triangle(sprite_triangles& out, const viewport& vp, const std::int32_t (&x)[3],
                          const std::int32_t (&y)[3], const float (&inv_w)[3], const float* const (&attr)[3],
                          const sprite_instance& sp, const glm::vec3& light) {
  placement p;
  if (!place_triangle(x, y, vp, p)) return;
  textured_triangle t;
  for (int k = 0; k < 3; ++k) {
    const int v = p.order[k];
    t.x[k] = x[v];
    t.y[k] = y[v];
    t.inv_w[k] = inv_w[v];
    t.u[k] = attr[v][0];
    t.v[k] = attr[v][1];
  }
  t.light[0] = light.r;
  t.light[1] = light.g;
  t.light[2] = light.b;
  t.texture = sp.texture.get();
  t.id = sp.id;
  keep_triangle(out.triangles, out.bins, t, p, vp);
}

}  // namespace

void setup_sprites(const std::vector<sprite_instance>& sprites, const camera& cam, const glm::mat4& view_proj,
                   const light_rig& rig, const viewport& vp, sprite_triangles& out) {
  out.triangles.clear();
  out.bins.clear();
  // (u, v) of each corner, with (0, 0) at the image's top-left; two halves.
  static constexpr float uv[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  static constexpr int halves[2][3] = {{0, 1, 2}, {0, 2, 3}};
  for (const sprite_instance& sp : sprites) {
    if (!sp.drawn || !sp.texture || sp.texture->width <= 0 || sp.texture->height <= 0) continue;
    const sprite_quad q = make_sprite_quad(sp, cam, rig);
    for (const auto& half : halves) {
      clip_vertex in[3];
      std::uint32_t codes_and = ~0u, codes_or = 0;
      for (int k = 0; k < 3; ++k) {
        in[k].pos = view_proj * glm::vec4(q.corner[half[k]], 1.0f);
        in[k].attr = {uv[half[k]][0], uv[half[k]][1], 0, 0, 0, 0};
        const std::uint32_t code = outcode(in[k].pos, vp.bounds);
        codes_and &= code;
        codes_or |= code;
      }
      if (codes_and & frustum_planes) continue;
      clip_and_emit(in, codes_or & clipping_planes, vp,
                    [&](const auto& x, const auto& y, const auto& iw, const auto& attr) {
                      emit_sprite_triangle(out, vp, x, y, iw, attr, sp, q.light);
                    });
    }
  }
  out.bins.sort(std::size_t(vp.tiles_x) * std::size_t(vp.tiles_y));
}

}  // namespace roomcast::render::detail
