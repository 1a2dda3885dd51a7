#include "renderer/mesh.hpp"

#include <glm/common.hpp>

namespace roomcast::render {

// glm::min/max keep the current bound when a coordinate is NaN (the comparison
// is false), so one bad `v` cannot poison the box.
void aabb::add(const glm::vec3& p) {
  min = glm::min(min, p);
  max = glm::max(max, p);
}

}  // namespace roomcast::render
