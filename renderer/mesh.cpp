#include "renderer/mesh.hpp"

#include <set>

#include <glm/common.hpp>

namespace roomcast::render {

// glm::min/max keep the current bound when a coordinate is NaN (the comparison
// is false), so one bad `v` cannot poison the box.
void aabb::add(const glm::vec3& p) {
  min = glm::min(min, p);
  max = glm::max(max, p);
}

bool mesh::textured() const {
  for (const auto& t : material_textures)
    if (t) return true;
  return false;
}

std::size_t mesh::texture_bytes() const {
  std::set<const texture*> seen;
  std::size_t total = 0;
  for (const auto& t : material_textures)
    if (t && seen.insert(t.get()).second) total += t->bytes();
  return total;
}

}  // namespace roomcast::render
