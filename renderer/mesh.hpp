#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "renderer/texture.hpp"

namespace roomcast::render {

// An axis-aligned box; empty (min > max) until a point is added.
struct aabb {
  glm::vec3 min{1e30f};
  glm::vec3 max{-1e30f};

  bool empty() const { return min.x > max.x; }
  void add(const glm::vec3& p);
  glm::vec3 center() const { return (min + max) * 0.5f; }
};

// An indexed triangle mesh loaded from one OBJ file. Immutable once built and
// shared (through shared_ptr<const mesh>) by every model that uses the asset,
// and by every frame in flight.
struct mesh {
  std::string name;  // the file it came from, for diagnostics

  // Unique vertices: one per (position, normal, texture coordinate) index
  // triple of the file.
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // unit length, or zero (ambient only)
  // Each vertex's `vt` (u, v), (0, 0) without one; empty when the file has
  // no `vt` and no material a texture (nothing samples them then).
  std::vector<glm::vec2> uvs;

  // Three vertex indices per triangle, in file order.
  std::vector<std::uint32_t> indices;
  // Per triangle, when `uvs` is kept: 1 when each of its corners has a `vt`
  // (what a model's texture override is drawn on). Empty: every triangle
  // counts as having them.
  std::vector<std::uint8_t> triangle_has_uv;
  // Per triangle: an index into `materials`.
  std::vector<std::uint32_t> triangle_material;
  // Each material's diffuse colour (MTL Kd); materials[0] is (1,1,1), used by
  // triangles without a material.
  std::vector<glm::vec3> materials{glm::vec3(1.0f)};
  // Per material, as `materials`: its map_Kd texture, null when it has none
  // or it could not be read; and the name the MTL gave it (empty: none).
  std::vector<std::shared_ptr<const texture>> material_textures{nullptr};
  std::vector<std::string> material_texture_names{std::string()};

  // Over every `v` of the file, used or not (docs/rendering.md: pivots, bare OBJ).
  aabb bounds;

  std::size_t triangle_count() const { return indices.size() / 3; }
  // Whether any material has a texture.
  bool textured() const;
  // Whether triangle `t` has texture coordinates of its own.
  bool has_uv(std::uint32_t t) const { return triangle_has_uv.empty() || triangle_has_uv[t] != 0; }
  // The memory of the distinct textures the mesh holds.
  std::size_t texture_bytes() const;
  std::size_t vertex_count() const { return positions.size(); }
};

}  // namespace roomcast::render
