#include "collision/walker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

namespace roomcast::collision {
namespace {

// Overlaps up to this deep (m) count as touching.
constexpr double touch_tolerance = 0.0005;
constexpr int slide_iterations = 4;
constexpr int recover_iterations = 4;

glm::dvec3 center_of(const world& w, const glm::dvec3& feet) {
  return feet + glm::dvec3(0, w.shape().half_height(), 0);
}

double cos_slope(const walk_rules& r) {
  return std::cos(r.max_slope * std::numbers::pi / 180);
}

// The capsule pushed out along its contacts, a few times over.
glm::dvec3 recover(const world& w, glm::dvec3 c, int iterations) {
  for (int i = 0; i < iterations; ++i) {
    const overlap o = w.overlap_at(c);
    if (o.depth <= touch_tolerance) break;
    const double len = glm::length(o.push);
    if (len < 1e-9) break;
    c += o.push * ((len + 2 * touch_tolerance) / len);
  }
  return c;
}

// The centre after moving by `move`, sliding along what it hits. With
// `flat_walls` a surface too steep to stand on turns the move along it
// horizontally, so walking into a wall never lifts the walker.
glm::dvec3 slide(const world& w, glm::dvec3 c, glm::dvec3 move, bool flat_walls, const walk_rules& r) {
  for (int i = 0; i < slide_iterations; ++i) {
    const double len = glm::length(move);
    if (len < 1e-7) break;
    const auto hit = w.sweep(c, c + move);
    if (!hit) return c + move;
    const double travel = std::max(0.0, hit->fraction * len - r.skin);
    c += move * (travel / len);
    glm::dvec3 rest = move * (1 - travel / len);
    glm::dvec3 n = hit->normal;
    if (flat_walls && n.y < cos_slope(r)) {
      n.y = 0;
      if (glm::length(n) < 1e-6) break;
      n = glm::normalize(n);
    }
    rest -= n * glm::dot(rest, n);
    move = rest;
  }
  return c;
}

// How far (m, up to `d`) the capsule can go straight along `dir` (unit)
// before touching, and what it touched.
double room_along(const world& w, const glm::dvec3& c, const glm::dvec3& dir, double d, const walk_rules& r,
                  std::optional<sweep_hit>* touched = nullptr) {
  const auto hit = w.sweep(c, c + dir * d);
  if (touched) *touched = hit;
  return hit ? std::max(0.0, hit->fraction * d - r.skin) : d;
}

// Whether what a downward sweep from centre `c` touched holds the walker: a
// surface flat enough, or the edge of a step (the capsule's round bottom
// meets an edge at a slant) with flat ground straight below the centre
// within `reach` of the feet. A slope too steep has itself straight below.
bool stands_on(const world& w, const glm::dvec3& c, const sweep_hit& ground, double reach,
               const walk_rules& r) {
  if (ground.normal.y >= cos_slope(r)) return true;
  const double h = w.shape().half_height();
  const auto below = w.ray(c, c - glm::dvec3(0, h + reach, 0));
  return below && below->normal.y >= cos_slope(r);
}

// On the ground: up by at most a step, across, and back down onto what is
// under, so steps and slopes are walked over.
glm::dvec3 walk_on_ground(const world& w, walker& s, glm::dvec3 c, const glm::dvec3& move,
                          const walk_rules& r) {
  const glm::dvec3 down(0, -1, 0);
  const double lift = room_along(w, c, -down, r.step_height, r);
  glm::dvec3 across = slide(w, c - down * lift, move, true, r);
  std::optional<sweep_hit> ground;
  const double drop = room_along(w, across, down, lift + r.step_height, r, &ground);
  if (!ground) {
    // Walked off an edge: fall from the height it walked at.
    s.grounded = false;
    return across + down * lift;
  }
  s.grounded = stands_on(w, across, *ground, lift + r.step_height, r);
  return across + down * drop;
}

// Gravity over `dt`, exact for constant acceleration, and landing.
glm::dvec3 fall(const world& w, walker& s, glm::dvec3 c, double dt, const walk_rules& r) {
  const glm::dvec3 down(0, -1, 0);
  const double v0 = s.vertical_speed;
  s.vertical_speed -= r.gravity * dt;
  const double dy = (v0 + s.vertical_speed) / 2 * dt;
  if (dy < 0 && !w.ray(c, c + down * r.fall_reach)) {
    // Nothing below: hover, standing on the air, so that a walker over the
    // void is not stepped (and woken) every frame for nothing.
    s.vertical_speed = 0;
    s.grounded = true;
    return c;
  }
  if (dy == 0) return c;
  const glm::dvec3 dir = dy < 0 ? down : -down;
  std::optional<sweep_hit> hit;
  const double go = room_along(w, c, dir, std::abs(dy), r, &hit);
  c += dir * go;
  if (!hit) return c;
  if (dy > 0) {
    s.vertical_speed = 0;  // a ceiling
  } else if (stands_on(w, c, *hit, r.step_height, r)) {
    s.vertical_speed = 0;
    s.grounded = true;
  } else {
    // A slope too steep to stand on: slide down along it.
    c = slide(w, c, dir * (std::abs(dy) - go), false, r);
  }
  return c;
}

}  // namespace

walker walk_step(const world& w, walker s, const walk_intent& in, double dt, const walk_rules& r) {
  if (!(dt > 0)) return s;
  glm::dvec3 c = recover(w, center_of(w, s.feet), recover_iterations);
  if (s.grounded && in.jump) {
    s.vertical_speed = r.jump_speed;
    s.grounded = false;
  }
  const glm::dvec3 move(in.velocity.x * dt, 0, in.velocity.y * dt);
  c = s.grounded ? walk_on_ground(w, s, c, move, r) : slide(w, c, move, true, r);
  if (!s.grounded) c = fall(w, s, c, dt, r);
  s.feet = c - glm::dvec3(0, w.shape().half_height(), 0);
  return s;
}

double overlap_depth(const world& w, const glm::dvec3& feet) {
  return w.overlap_at(center_of(w, feet)).depth;
}

bool clear_of_triangles(const world& w, const glm::dvec3& feet) {
  return overlap_depth(w, feet) <= 0.001;
}

bool shut_in(const world& w, const glm::dvec3& feet) {
  return w.inside_solid(center_of(w, feet));
}

bool fits(const world& w, const glm::dvec3& feet) {
  return clear_of_triangles(w, feet) && !shut_in(w, feet);
}

std::optional<glm::dvec3> free_spot(const world& w, const glm::dvec3& feet) {
  // Elsewhere a spot must also have ground below, so that no one is put
  // under a floor or out over the void. The first spot tried that is clear
  // of the triangles stands in when none near will do (in a room whose mesh
  // is wound inward everything looks shut in).
  std::optional<glm::dvec3> clear;
  if (clear_of_triangles(w, feet)) {
    if (!shut_in(w, feet)) return feet;
    clear = feet;
  }
  const auto try_spot = [&](const glm::dvec3& f) {
    if (!clear_of_triangles(w, f)) return false;
    if (!clear) clear = f;
    const glm::dvec3 c = center_of(w, f);
    return !shut_in(w, f) && w.ray(c, c - glm::dvec3(0, walk_rules{}.fall_reach, 0));
  };
  const glm::dvec3 lift(0, w.shape().half_height(), 0);
  const glm::dvec3 out = recover(w, center_of(w, feet), 16) - lift;
  if (glm::length(out - feet) < 1.0 && try_spot(out)) return out;
  // The grid's points nearest first, made once.
  static const std::vector<glm::dvec3> offsets = [] {
    constexpr int n = 12;
    constexpr double cell = 0.25;
    std::vector<glm::dvec3> v;
    for (int x = -n; x <= n; ++x)
      for (int y = -n; y <= n; ++y)
        for (int z = -n; z <= n; ++z)
          if (x * x + y * y + z * z <= n * n) v.emplace_back(x * cell, y * cell, z * cell);
    std::stable_sort(v.begin(), v.end(), [](const glm::dvec3& a, const glm::dvec3& b) {
      return glm::dot(a, a) < glm::dot(b, b);
    });
    return v;
  }();
  for (const glm::dvec3& o : offsets)
    if (try_spot(feet + o)) return feet + o;
  return clear;
}

}  // namespace roomcast::collision
