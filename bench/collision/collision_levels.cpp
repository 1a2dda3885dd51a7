#include "bench/collision/collision_levels.hpp"

#include <cmath>
#include <stdexcept>

#include "level/scene_builder.hpp"

namespace roomcast::bench {

render::scene default_scene(level::asset_store& assets) {
  const auto levels = std::filesystem::path(ROOMCAST_SOURCE_DIR) / "levels";
  auto opened = level::open_level(levels / "default.json", assets);
  if (!opened) throw std::runtime_error(opened.message());
  auto built = level::build_scene(opened->level, opened->level_dir, assets);
  if (!built) throw std::runtime_error(built.message());
  return std::move(built->scene);
}

render::scene ground_scene(int n) {
  auto m = std::make_shared<render::mesh>();
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const float x = 0.05f * float(i - n / 2), z = 0.05f * float(j - n / 2);
      const glm::vec3 p(x, 0.05f * std::sin(x) * std::cos(z), z);
      m->positions.push_back(p);
      m->normals.push_back(glm::vec3(0, 1, 0));
      m->bounds.add(p);
    }
  const auto at = [&](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      for (std::uint32_t k :
           {at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i + 1, j)})
        m->indices.push_back(k);
      m->triangle_material.push_back(0);
      m->triangle_material.push_back(0);
    }
  render::scene s;
  render::model_instance inst;
  inst.mesh = m;
  inst.pivot = render::pivot_mode::origin;
  s.models.push_back(inst);
  return s;
}

}  // namespace roomcast::bench
