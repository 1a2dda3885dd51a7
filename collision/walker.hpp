#pragma once

#include <optional>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "collision/collision_world.hpp"

namespace roomcast::collision {

// How a walker moves: docs/protocol.md "Walking and flying".
struct walk_rules {
  double step_height = 0.35;  // m: a riser up to this is climbed, higher stops
  double max_slope = 45;      // degrees: steeper ground is not stood on
  double gravity = 9.81;      // m/s²
  double jump_speed = 4.0;    // m/s up, about 0.8 m high
  // How far a walker stays off what it touches, so that the next sweep starts free.
  double skin = 0.01;
  // A fall with no ground this far below does not start: a level without a
  // floor, or a camera put over the void, hovers instead of falling forever.
  double fall_reach = 100;
};

// The state of one walking capsule.
struct walker {
  glm::dvec3 feet{0.0};
  double vertical_speed = 0;  // m/s, up positive
  bool grounded = false;
};

// What the held keys ask of a walker for one step.
struct walk_intent {
  glm::dvec2 velocity{0.0};  // horizontal, (x, z) m/s
  bool jump = false;
};

// Steps the walker advances by are at most this long (s): with sweeps no wall
// is tunnelled through at any speed; the bound keeps stairs and landings smooth.
inline constexpr double max_substep = 1.0 / 60;

// One step of `dt` (at most max_substep): out of any overlap, then jump,
// the horizontal move (sliding along walls, up steps and walkable slopes,
// down steps when on the ground), then gravity and landing.
walker walk_step(const world& w, walker s, const walk_intent& in, double dt, const walk_rules& rules = {});

// How deep the capsule standing on `feet` overlaps the geometry (0: free).
double overlap_depth(const world& w, const glm::dvec3& feet);

// Whether the capsule standing on `feet` overlaps no triangle by more than 1 mm.
bool clear_of_triangles(const world& w, const glm::dvec3& feet);
// Whether it is shut inside a closed solid (world::inside_solid at its centre).
bool shut_in(const world& w, const glm::dvec3& feet);
// Whether it is in the open: clear of the triangles and not shut in.
bool fits(const world& w, const glm::dvec3& feet);

// The free place for the capsule nearest to `feet`: `feet` itself when the
// capsule fits there, else, of the spots where it fits with ground within
// walk_rules::fall_reach below, the one out along the contacts or else the
// nearest of a 0.25 m grid within 3 m. When none near will do (in a small
// closed room wound inward, everything looks shut in), the first spot tried
// that is clear of the triangles; none when there is no room at all.
std::optional<glm::dvec3> free_spot(const world& w, const glm::dvec3& feet);

}  // namespace roomcast::collision
