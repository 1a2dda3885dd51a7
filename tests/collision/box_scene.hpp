#pragma once

#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "renderer/mesh.hpp"
#include "renderer/scene.hpp"

namespace roomcast::test {

// An axis-aligned box from `lo` to `hi`.
struct box {
  glm::vec3 lo, hi;
};

// One mesh of closed boxes, faces wound outward, in world space.
inline std::shared_ptr<const render::mesh> box_mesh(const std::vector<box>& boxes) {
  auto m = std::make_shared<render::mesh>();
  m->name = "boxes";
  for (const box& b : boxes) {
    const auto base = std::uint32_t(m->positions.size());
    for (int i = 0; i < 8; ++i) {
      const glm::vec3 p((i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y, (i & 4) ? b.hi.z : b.lo.z);
      m->positions.push_back(p);
      m->normals.push_back(glm::vec3(0.0f));
      m->bounds.add(p);
    }
    // Each face as two triangles, counter-clockwise seen from outside.
    const std::uint32_t faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                       {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    for (const auto& f : faces)
      for (std::uint32_t k : {f[0], f[1], f[2], f[0], f[2], f[3]}) m->indices.push_back(base + k);
    for (int t = 0; t < 12; ++t) m->triangle_material.push_back(0);
  }
  return m;
}

// A model of `mesh` as it stands, with pivot "origin" so its vertices are world space.
inline render::model_instance placed(std::shared_ptr<const render::mesh> mesh, glm::vec3 position = {},
                                     glm::vec3 scale = glm::vec3(1.0f)) {
  render::model_instance m;
  m.mesh = std::move(mesh);
  m.position = position;
  m.scale = scale;
  m.pivot = render::pivot_mode::origin;
  return m;
}

}  // namespace roomcast::test
