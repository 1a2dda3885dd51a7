#include "level/picking.hpp"

#include <cmath>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <glm/trigonometric.hpp>

#include "level/scene_builder.hpp"
#include "renderer/transform.hpp"

namespace roomcast::level {
namespace {

struct ray {
  glm::dvec3 origin, dir;
};

// The rasterizer maps clip space to pixels as x = (ndc.x / 2 + 1/2) w, y = (1/2 - ndc.y / 2) h.
ray pixel_ray(const render::scene& s, const render::camera& cam, int width, int height, int x, int y) {
  const double nx = 2.0 * (x + 0.5) / width - 1.0;
  const double ny = 1.0 - 2.0 * (y + 0.5) / height;
  const glm::dmat4 inv = glm::inverse(render::projection_matrix(s.fov, double(width) / double(height)) *
                                      render::view_matrix(cam));
  const glm::dvec4 a = inv * glm::dvec4(nx, ny, -1.0, 1.0);
  const glm::dvec4 b = inv * glm::dvec4(nx, ny, 1.0, 1.0);
  const glm::dvec3 origin = glm::dvec3(cam.position);
  return {origin, glm::normalize(glm::dvec3(b) / b.w - glm::dvec3(a) / a.w)};
}

// Möller-Trumbore; the distance along the ray, or infinity.
double hit_triangle(const ray& r, const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2) {
  const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
  const glm::dvec3 pv = glm::cross(r.dir, e2);
  const double det = glm::dot(e1, pv);
  constexpr double none = std::numeric_limits<double>::infinity();
  if (std::fabs(det) < 1e-18) return none;
  const double inv = 1.0 / det;
  const glm::dvec3 tv = r.origin - p0;
  const double u = glm::dot(tv, pv) * inv;
  if (u < -1e-9 || u > 1 + 1e-9) return none;
  const glm::dvec3 qv = glm::cross(tv, e1);
  const double v = glm::dot(r.dir, qv) * inv;
  if (v < -1e-9 || u + v > 1 + 1e-9) return none;
  const double t = glm::dot(e2, qv) * inv;
  return t > 0 ? t : none;
}

double hit_model(const ray& r, const render::model_instance& m) {
  double best = std::numeric_limits<double>::infinity();
  if (!m.mesh) return best;
  const glm::dmat4 mm = render::model_matrix(m);
  const auto world = [&](std::uint32_t i) {
    return glm::dvec3(mm * glm::dvec4(glm::dvec3(m.mesh->positions[i]), 1.0));
  };
  const auto& idx = m.mesh->indices;
  for (std::size_t t = 0; t + 2 < idx.size(); t += 3)
    best = std::min(best, hit_triangle(r, world(idx[t]), world(idx[t + 1]), world(idx[t + 2])));
  return best;
}

// The sprite's quad lies in the vertical plane through its position facing
// `facing`, as the rasterizer builds it.
double hit_sprite(const ray& r, const render::sprite_instance& sp, const render::camera& cam) {
  glm::dvec3 facing;
  if (sp.billboard) {
    facing = glm::dvec3(cam.position.x - sp.position.x, 0.0, cam.position.z - sp.position.z);
    if (glm::dot(facing, facing) < 1e-12) {
      const glm::dvec3 f = render::camera_forward(cam);
      facing = -glm::dvec3(f.x, 0.0, f.z);
    }
    if (glm::dot(facing, facing) < 1e-12) facing = {0, 0, 1};
  } else {
    const double yaw = glm::radians(double(sp.yaw));
    facing = {std::sin(yaw), 0.0, std::cos(yaw)};
  }
  facing = glm::normalize(facing);
  const double denom = glm::dot(r.dir, facing);
  if (std::fabs(denom) < 1e-12) return std::numeric_limits<double>::infinity();
  const double t = glm::dot(glm::dvec3(sp.position) - r.origin, facing) / denom;
  return t > 0 ? t : std::numeric_limits<double>::infinity();
}

// Where the ray meets the plane through `at` with `normal`; none when parallel or behind.
std::optional<glm::dvec3> on_plane(const ray& r, const glm::dvec3& at, const glm::dvec3& normal) {
  const double denom = glm::dot(r.dir, normal);
  if (std::fabs(denom) < 1e-12) return std::nullopt;
  const double t = glm::dot(at - r.origin, normal) / denom;
  if (t <= 0) return std::nullopt;
  return r.origin + r.dir * t;
}

// The point of the line through `at` along `dir` nearest the ray.
std::optional<glm::dvec3> on_line(const ray& r, const glm::dvec3& at, const glm::dvec3& dir) {
  const glm::dvec3 w = at - r.origin;
  const double b = glm::dot(r.dir, dir), denom = 1.0 - b * b;
  if (denom < 1e-12) return std::nullopt;
  const double s = (b * glm::dot(w, r.dir) - glm::dot(w, dir)) / denom;
  return at + dir * s;
}

std::optional<glm::dvec3> on_handle(const ray& r, const render::handle_set& h, render::handle_axis axis) {
  using render::handle_axis;
  if (axis == handle_axis::xyz) return h.centre;
  if (axis == handle_axis::xy) return on_plane(r, h.centre, glm::cross(h.axes[0], h.axes[1]));
  if (axis == handle_axis::yz) return on_plane(r, h.centre, glm::cross(h.axes[1], h.axes[2]));
  if (axis == handle_axis::xz) return on_plane(r, h.centre, glm::cross(h.axes[0], h.axes[2]));
  const glm::dvec3 dir = h.axes[std::size_t(axis)];
  return h.kind == render::handle_kind::rotate ? on_plane(r, h.centre, dir) : on_line(r, h.centre, dir);
}

std::optional<pick_hit> pick_overlay(const render::scene& s, const ray& r, std::uint32_t id,
                                     const render::handle_set& handles) {
  pick_hit hit;
  std::optional<glm::dvec3> p;
  if (const auto h = render::handle_of(id); h && h->first == handles.kind) {
    hit.handle = h;
    p = on_handle(r, handles, h->second);
  } else if ((id & ~0xfffffffu) == render::light_id_bit && (id & 0xfffffffu) != 0 &&
             (id & 0xfffffffu) <= s.lights.size()) {
    hit.light = true;
    hit.index = (id & 0xfffffffu) - 1;
    p = glm::dvec3(s.lights[hit.index].position);
  } else {
    return std::nullopt;
  }
  if (p) hit.position = std::array<double, 3>{p->x, p->y, p->z};
  return hit;
}

}  // namespace

render::handle_set handles_at(const render::scene& s, std::uint32_t id, render::handle_kind kind) {
  render::handle_set h;
  const std::uint32_t index = (id & 0xfffffffu) - 1;
  if ((id & 0xf0000000u) == level::sprite_id_bit && index < s.sprites.size()) {
    h.kind = render::handle_kind::translate;
    h.centre = glm::dvec3(s.sprites[index].position);
  } else if ((id & 0xf0000000u) == render::light_id_bit && index < s.lights.size()) {
    h.kind = render::handle_kind::translate;
    h.centre = glm::dvec3(s.lights[index].position);
  } else if ((id & 0xf0000000u) == 0 && index < s.models.size()) {
    h.kind = kind;
    h.centre = glm::dvec3(s.models[index].position);
    h.axes = render::handle_axes(kind, glm::dvec3(s.models[index].rotation));
  }
  if (kind == render::handle_kind::none) h.kind = kind;
  return h;
}

render::handle_set handles_around(const render::scene& s, std::span<const std::uint32_t> ids,
                                  render::handle_kind kind) {
  if (ids.size() == 1) return handles_at(s, ids.front(), kind);
  render::handle_set h;
  std::size_t found = 0;
  bool model = false;
  for (const std::uint32_t id : ids) {
    const render::handle_set one = handles_at(s, id, kind);
    if (one.kind == render::handle_kind::none && kind != render::handle_kind::none) continue;
    h.centre += one.centre;
    found += 1;
    model = model || (id & 0xf0000000u) == 0;
  }
  if (found == 0) return {};
  h.centre /= double(found);
  h.kind = model ? kind : render::handle_kind::translate;
  if (kind == render::handle_kind::none) h.kind = kind;
  return h;
}

std::optional<pick_hit> pick(const render::scene& s, const render::camera& cam, int width, int height, int x,
                             int y, std::uint32_t id, const render::handle_set& handles) {
  if (id == 0 || width <= 0 || height <= 0) return std::nullopt;
  if ((id & (render::handle_id_bit | render::light_id_bit)) && !(id & 0xc0000000u))
    return pick_overlay(s, pixel_ray(s, cam, width, height, x, y), id, handles);
  pick_hit hit;
  double t = std::numeric_limits<double>::infinity();
  const ray r = pixel_ray(s, cam, width, height, x, y);
  bool found = false;
  for (std::size_t i = 0; i < s.models.size() && !found; ++i)
    if (s.models[i].id == id) {
      found = true;
      hit.index = i;
      t = hit_model(r, s.models[i]);
    }
  for (std::size_t i = 0; i < s.sprites.size() && !found; ++i)
    if (s.sprites[i].id == id) {
      found = true;
      hit.sprite = true;
      hit.index = i;
      t = hit_sprite(r, s.sprites[i], cam);
    }
  if (!found) return std::nullopt;
  if (std::isfinite(t)) {
    const glm::dvec3 p = r.origin + r.dir * t;
    hit.position = std::array<double, 3>{p.x, p.y, p.z};
  }
  return hit;
}

}  // namespace roomcast::level
