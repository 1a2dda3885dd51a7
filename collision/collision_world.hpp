#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "renderer/scene.hpp"

namespace roomcast::collision {

// The upright capsule a walker is: `radius` and total `height`, its feet at
// the bottom of the lower hemisphere.
struct capsule {
  double radius = 0.25;
  double height = 1.8;
  double half_height() const { return height / 2; }
};

// The first thing a capsule moving from one centre to another touches.
struct sweep_hit {
  double fraction = 1;         // of the way, 0..1
  glm::dvec3 normal{0, 1, 0};  // unit, pointing from the geometry toward the capsule
};

// How far a capsule overlaps the geometry: the deepest contact's depth
// (0 when it overlaps nothing) and the move that would take it out of every
// contact found.
struct overlap {
  double depth = 0;
  glm::dvec3 push{0.0};
};

// The triangles of every colliding model of a scene, in world space, as a
// Bullet collision world. One per running session. Each asset's mesh becomes
// one BVH shared by all its instances (a scaled BVH shape per instance), and
// sync rebuilds only the instances that changed. Queries and sync may come
// from different threads (the clients' strands and the session's): a mutex
// orders them, since Bullet's broadphase keeps scratch state in queries.
class world {
 public:
  explicit world(capsule shape = {});
  ~world();
  world(const world&) = delete;
  world& operator=(const world&) = delete;

  // Brings the bodies in line with scene.models (sprites do not block):
  // an instance whose mesh, transform and collide switch are unchanged keeps
  // its body. Returns how many bodies were made or moved.
  std::size_t sync(const render::scene& scene);

  // The first hit of the capsule swept from centre `from` to centre `to`.
  std::optional<sweep_hit> sweep(const glm::dvec3& from, const glm::dvec3& to) const;
  // The first hit of the line from `from` to `to` (no capsule).
  std::optional<sweep_hit> ray(const glm::dvec3& from, const glm::dvec3& to) const;
  // The capsule's overlap with the geometry at centre `center`.
  overlap overlap_at(const glm::dvec3& center) const;
  // Whether `point` is inside a closed solid: looking up and both ways along
  // x and z, the first triangle seen within solid_reach is seen from behind
  // (meshes are taken to be wound outward, so the air sees their front).
  // Down is not asked: a solid's bottom and the floor under it are often one
  // plane. A room whose mesh is wound inward looks solid from inside, but
  // only up to about solid_reach across: beyond it a direction is open.
  static constexpr double solid_reach = 10;  // m
  bool inside_solid(const glm::dvec3& point) const;

  // Counts the syncs that changed something: a walker settles again when it moves on.
  std::uint64_t revision() const { return revision_.load(); }

  const capsule& shape() const { return shape_; }
  std::size_t bodies() const;
  std::uint64_t triangles() const;

 private:
  struct impl;
  capsule shape_;
  mutable std::mutex mutex_;
  std::atomic<std::uint64_t> revision_{0};
  std::unique_ptr<impl> impl_;
};

}  // namespace roomcast::collision
